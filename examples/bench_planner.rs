//! Wall time of each planner subproblem on a scene, and of whole plans, beside clarabel's own
//! solve time (the floor), so the modelling overhead shows.
//!
//!     cargo run --release --example bench_planner -- scenes/paper.toml [repeats]

use std::path::PathBuf;
use std::time::Instant;

use covert_twin::plan::trajectory;
use covert_twin::scene::Craft;
use covert_twin::plan::{self, init, power, schedule, Scheme};
use covert_twin::Scene;

fn time<T>(repeats: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut out = f();
    let start = Instant::now();
    for _ in 1..repeats {
        out = f();
    }
    let total = if repeats > 1 { start.elapsed().as_secs_f64() / (repeats - 1) as f64 } else { f64::NAN };
    (total, out)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(args.next().unwrap_or_else(|| "scenes/paper.toml".into()));
    let repeats: usize = args.next().map(|r| r.parse()).transpose()?.unwrap_or(5).max(2);
    let scene = Scene::load(&path)?;
    println!("scene {} (N = {}, K = {}), {} timed repeats after one warm-up\n", scene.name, scene.slots, scene.ues.len(), repeats - 1);
    println!("| subproblem | wall ms | clarabel ms | IPM iterations | variables | rows | cones |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    let (t, start) = time(repeats, || init::initial_slots(&scene).expect("initial point"));
    println!("| IFTR initial point | {:.2} | – | – | – | – | – |", t * 1e3);
    let (t, (sched, out)) = time(repeats, || schedule::optimise(&scene, &start).expect("P1"));
    println!("| P1.1 scheduling (whole PSCA, {} LPs) | {:.2} | {:.2} | – | – | – | – |", out.solves, t * 1e3, out.solver_s * 1e3);
    let (t, (powered, out)) = time(repeats, || power::optimise(&scene, &sched).expect("P2"));
    println!("| P2 power (exact, one solve) | {:.2} | {:.2} | – | – | – | – |", t * 1e3, out.solver_s * 1e3);
    for (name, craft) in [("P4.2 UCJ step", Craft::Ucj), ("P5.2 UIRS step", Craft::Uirs)] {
        match time(repeats, || trajectory::sca_step(&scene, &powered, craft, scene.solver.trust_initial_m)) {
            (t, Ok((_, s))) => println!("| {name} (one SCA solve) | {:.2} | {:.2} | {} | {} | {} | {} |", t * 1e3, s.solver_s * 1e3, s.iterations, s.variables, s.rows, s.cones),
            (t, Err(e)) => println!("| {name} (one SCA solve) | {:.2} | failed: {e} | | | | |", t * 1e3),
        }
    }
    println!();
    println!("| scheme | wall s | clarabel s | conic solves | outer iterations | mAEE bits/J |");
    println!("|---|---:|---:|---:|---:|---:|");
    for scheme in [Scheme::Cd, Scheme::Td, Scheme::Jtcd] {
        let p = plan::plan(&scene, scheme, &mut [])?;
        let solver: f64 = p.history.iter().map(|h| h.solver_s()).sum();
        let solves: usize = p.history.iter().map(|h| h.conic_solves()).sum();
        println!("| {} | {:.2} | {:.2} | {} | {} | {:.1} |", scheme.name(), p.wall_s, solver, solves, p.history.len() - 1, p.metrics.maee);
    }
    Ok(())
}
