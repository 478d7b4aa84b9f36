//! Times the beam block's Algorithm 1 on single slots of a scene's initial point: solves,
//! clarabel time, rank-penalty steps and the final gap per slot.
//!
//!     cargo run --release --example bench_sdr -- scenes/paper.toml [slots] [bound|exact]

use std::time::Instant;

use covert_twin::planner::sca::Outcome;
use covert_twin::planner::blocks::sdr;
use covert_twin::planner::starts::circles;
use covert_twin::settings::Covertness;
use covert_twin::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (scene, mut solver) = Scene::load(std::path::Path::new(&args.next().unwrap_or_else(|| "scenes/paper.toml".into())))?;
    let count: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(3);
    if args.next().as_deref() == Some("exact") {
        solver.covertness = Covertness::Exact;
    }
    let (_, slots) = circles::initial_point(&scene, &solver)?;
    println!("L = {}, covertness {:?}", scene.irs.elements(), solver.covertness);
    println!("| slot | wall s | solves | clarabel s | IPM iterations | steps | gap | extraction | Bob gain / L² |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---|---:|");
    let step = (slots.len() / count.max(1)).max(1);
    for n in (0..slots.len()).step_by(step).take(count) {
        let mut outcome = Outcome::default();
        let t = Instant::now();
        let (_, r) = sdr::slot(&scene, &solver, n, &slots[n], &mut outcome).map_err(|e| format!("slot {n}: {e}"))?;
        println!(
            "| {n} | {:.2} | {} | {:.2} | {} | {} | {:.1e} | {:?} | {:.6} |",
            t.elapsed().as_secs_f64(),
            outcome.solves,
            outcome.solver_s,
            outcome.ipm_iterations,
            r.steps,
            r.gap.unwrap_or(f64::NAN),
            r.extraction,
            r.bob_gain / scene.irs.max_array_gain()
        );
    }
    Ok(())
}
