//! How a plan flies in wind: tracking error, violations, flown mAEE, the empirical covert
//! fraction and the exact ζ* at the flown positions against gust strength (no mean wind) and
//! against a mean wind along x (no gusts),
//! with the scene's drag coefficient (or 0.1/s where the scene has no wind).
//!
//!     cargo run --release --example wind -- scenes/paper.toml PLAN.json [trials]

use std::path::PathBuf;

use covert_twin::plan::Plan;
use covert_twin::scene::Wind;
use covert_twin::twin::{self, Options};
use covert_twin::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (scene, _) = Scene::load(&PathBuf::from(args.next().unwrap_or_else(|| "scenes/paper.toml".into())))?;
    let plan = Plan::from_json(&std::fs::read_to_string(args.next().ok_or("give a plan.json")?)?)?;
    let trials: usize = args.next().map(|t| t.parse()).transpose()?.unwrap_or(2000);
    let drag = scene.simulation.wind.map_or(0.1, |w| w.drag_per_s);
    println!("scene {}, plan mAEE {:.1} bits/J, position margin {} m, drag {drag}/s, {trials} trials, gust time constant 2 s, thrust authority by default\n", scene.name, plan.metrics.maee, plan.solver.position_margin_m);
    // ζ* with the exact array factor of the plan's phases at the flown positions: what the
    // position error does to covertness, free of the Monte-Carlo noise of the covert verdict.
    println!("| mean wind m/s | gust σ m/s | max tracking error m | violations | flown mAEE bits/J | flown / planned | covert slots | min exact ζ* flown | slots with exact ζ* < 1 − ε |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let cases = [
        (0.0, 0.0),
        (0.0, 0.25),
        (0.0, 0.5),
        (0.0, 1.0),
        (0.0, 2.0),
        (0.0, 3.0),
        (0.0, 5.0),
        (2.0, 0.0),
        (5.0, 0.0),
        (10.0, 0.0),
    ];
    for (mean, gust) in cases {
        let mut s = scene.clone();
        s.simulation.wind =
            Some(Wind { mean_mps: [mean, 0.0, 0.0], gust_std_mps: gust, gust_time_constant_s: 2.0, drag_per_s: drag });
        let (report, _) = twin::simulate(&s, &plan, Options { trials: Some(trials), ..Options::default() })?;
        let r = &report.summary;
        let n = report.slots.len();
        let below = ((1.0 - r.exact_covert_slot_fraction) * n as f64).round() as usize;
        println!(
            "| {mean} | {gust} | {:.3} | {} | {:.1} | {:.4} | {:.1} % | {:.5} | {below} of {n} |",
            r.max_tracking_error_m,
            r.violations.len(),
            r.maee_flown,
            r.maee_flown / r.maee_planned,
            100.0 * r.covert_slot_fraction,
            r.min_zeta_exact
        );
    }
    Ok(())
}
