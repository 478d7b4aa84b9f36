//! The multi-start planner's initial points on a scene: each UE's best static UIRS and UCJ
//! positions (the tours' targets) and every start's initial mAEE.
//!
//!     cargo run --release --example starts -- scenes/paper.toml [count]

use std::path::PathBuf;

use covert_twin::plan::metrics;
use covert_twin::planner::starts;
use covert_twin::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(args.next().unwrap_or_else(|| "scenes/paper.toml".into()));
    let count: usize = args.next().map(|c| c.parse()).transpose()?.unwrap_or(8);
    let scene = Scene::load(&path)?;
    println!("| UE | UE position m | best UIRS m | best UCJ m | SINR at the covert cap | rate Mb/s |");
    println!("|---:|---|---|---|---:|---:|");
    for (k, b) in starts::best_positions(&scene).iter().enumerate() {
        let u = scene.ues[k];
        println!(
            "| {k} | ({:.1}, {:.1}) | ({:.1}, {:.1}) | ({:.1}, {:.1}) | {:.3} | {:.1} |",
            u.x, u.y, b.q_r.x, b.q_r.y, b.q_j.x, b.q_j.y, b.sinr, scene.radio.bandwidth_hz * b.sinr.ln_1p() / std::f64::consts::LN_2 / 1e6
        );
    }
    println!();
    for s in starts::initial_points(&scene, count)? {
        match s.slots {
            Ok(slots) => println!("{}: initial mAEE {:.1} bits/J", s.label, metrics(&scene, &slots).maee),
            Err(e) => println!("{}: {e}", s.label),
        }
    }
    Ok(())
}
