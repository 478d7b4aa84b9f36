//! Wall time of the twin on a scene: the physics loop alone, the flight checks, and whole
//! simulations (ℵ → ∞ and ℵ = 10⁶, the scene's trials per hypothesis per Willie per slot),
//! on one thread and on all of them.
//!
//!     cargo run --release --example bench_twin -- scenes/paper.toml [trials]

use std::path::PathBuf;
use std::time::Instant;

use covert_twin::model::radiometer::ChannelUses;
use covert_twin::plan::Scheme;
use covert_twin::planner;
use covert_twin::twin::{self, collide, flight, Options};
use covert_twin::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (scene, solver) = Scene::load(&PathBuf::from(args.next().unwrap_or_else(|| "scenes/paper.toml".into())))?;
    let trials: usize = args.next().map(|t| t.parse()).transpose()?.unwrap_or(10_000);
    let plan = planner::plan(&scene, &solver, Scheme::Jtcd, &mut [])?;
    let steps = scene.slots * scene.simulation.physics_substeps;
    println!(
        "scene {} (N = {}, {} physics steps, K = {}), {} trials per hypothesis per Willie per slot\n",
        scene.name,
        scene.slots,
        steps,
        scene.ues.len(),
        trials
    );
    println!("| stage | threads | wall s |");
    println!("|---|---:|---:|");
    let t = Instant::now();
    let (f, contacts) = flight::fly(&scene, &plan);
    let fly_s = t.elapsed().as_secs_f64();
    println!("| physics loop (rapier, controller) | 1 | {fly_s:.3} ({:.1} µs per step) |", 1e6 * fly_s / steps as f64);
    let t = Instant::now();
    let _ = collide::check_flight(&scene, &f, &contacts);
    println!("| flight checks (parry3d distance, zone, limits) | 1 | {:.3} |", t.elapsed().as_secs_f64());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for (name, uses) in [("ℵ → ∞", ChannelUses::Infinite), ("ℵ = 10⁶", ChannelUses::Finite(1_000_000))] {
        for threads in [1, cores] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
            let t = Instant::now();
            let (report, _) = pool.install(|| {
                twin::simulate(
                    &scene,
                    &plan,
                    Options { trials: Some(trials), channel_uses: Some(uses), ..Options::default() },
                )
            })?;
            println!("| whole simulation, {name} | {threads} | {:.3} |", t.elapsed().as_secs_f64());
            assert!(report.slots.len() == scene.slots);
        }
    }
    Ok(())
}
