//! How a mission flies in wind: open loop (the plan made for still air) against the plan made
//! for the wind it meets (`[mission.design_wind]`: the reserve for the autopilot, the
//! propulsion at the airspeed), each flown in the twin over several gust draws: tracking
//! error, violations, flown mAEE and covert slots, against gust strength (no mean wind) and
//! against a mean wind along x, with the scene's drag coefficient (or 0.1/s where it has no
//! wind) and a gust time constant of 2 s; and the plan for the wind flown in closed loop
//! (the twin re-planning every EVERY_S of a comma-separated list, and past the scene's
//! `replan_tracking_m` off the path), with each re-plan's compute time. MEAN GUST flies that
//! one case alone.
//!
//!     cargo run --release --example wind -- scenes/paper.toml [trials] [draws] [EVERY_S,…] [MEAN GUST]

use std::path::{Path, PathBuf};

use covert_twin::plan::{Plan, Scheme};
use covert_twin::planner;
use covert_twin::scene::{DesignWind, Replanning, Wind};
use covert_twin::twin::{self, Options};
use covert_twin::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(args.next().unwrap_or_else(|| "scenes/paper.toml".into()));
    let trials: usize = args.next().map(|t| t.parse()).transpose()?.unwrap_or(200);
    let draws: u64 = args.next().map(|t| t.parse()).transpose()?.unwrap_or(5);
    let every: Vec<f64> = match args.next() {
        Some(list) => list.split(',').map(str::parse).collect::<Result<_, _>>()?,
        None => vec![1.0, 3.0, 10.0],
    };
    let only: Option<(f64, f64)> = match (args.next(), args.next()) {
        (Some(m), Some(g)) => Some((m.parse()?, g.parse()?)),
        _ => None,
    };
    let (scene, solver) = Scene::load(&path)?;
    let text = std::fs::read_to_string(&path)?;
    let drag = scene.simulation.wind.map_or(0.1, |w| w.drag_per_s);
    let plan = |s: &Scene| planner::plan(s, &solver, Scheme::Jtcd, &mut []);
    let calm = DesignWind { mean_mps: [0.0; 3], gust_std_mps: 0.0, drag_per_s: drag };
    let still = Scene::from_toml_str(&with_design_wind(&text, &path, &calm)?, &path)?.0;
    let open = plan(&still)?;
    println!("scene {}, JTCD, drag {drag}/s, gust time constant 2 s, {trials} trials, {draws} gust draws per row (seeds 1–{draws}); still-air plan {:.1} bits/J; closed loop re-planning every {every:?} s (and past {} m off the path), δt = {} s\n", scene.name, open.metrics.maee, scene.simulation.replan_tracking_m, scene.slot_s);
    println!("| mean wind m/s | gust σ m/s | flight | planned bits/J | ÷ still-air plan | max tracking error m | violations (all draws) | flown bits/J: mean, least | flown ÷ planned: mean, least | APC flown ÷ planned | covert slots, least | re-plans (refused) | compute per re-plan s: mean, most |");
    println!("|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let cases = [(0.0, 0.25), (0.0, 1.0), (0.0, 2.0), (0.0, 3.0), (2.0, 0.0), (5.0, 0.0), (10.0, 0.0), (5.0, 2.0)];
    for (mean, gust) in cases.into_iter().filter(|c| only.is_none_or(|o| o == *c)) {
        let wind = Wind { mean_mps: [mean, 0.0, 0.0], gust_std_mps: gust, gust_time_constant_s: 2.0, drag_per_s: drag };
        let design = DesignWind::from(wind);
        let windy = Scene::from_toml_str(&with_design_wind(&text, &path, &design)?, &path)?.0;
        let designed = plan(&windy)?;
        let mut flights: Vec<(String, &Scene, &Plan, Option<Replanning>)> =
            vec![("open loop".into(), &still, &open), ("for this wind".into(), &windy, &designed)]
                .into_iter()
                .map(|(l, s, p)| (l, s, p, None))
                .collect();
        for &every_s in &every {
            let replan = Replanning { every_s, tracking_m: windy.simulation.replan_tracking_m };
            flights.push((format!("for this wind, closed loop every {every_s} s"), &windy, &designed, Some(replan)));
        }
        for (label, s, p, replan) in flights {
            let (mut err, mut violations, mut flown, mut ratios, mut apc, mut covert) =
                (0.0f64, 0, Vec::new(), Vec::new(), Vec::new(), 1.0f64);
            let (mut replans, mut refused, mut compute) = (0, 0, Vec::new());
            for seed in 1..=draws {
                let mut fly = s.clone();
                fly.simulation.wind = Some(wind);
                fly.simulation.seed = seed;
                let report = twin::simulate(&fly, p, Options { trials: Some(trials), replan, ..Options::default() })?.0;
                let r = &report.summary;
                err = err.max(r.max_tracking_error_m);
                violations += r.violations.len();
                flown.push(r.maee_flown);
                ratios.push(r.maee_flown / r.maee_planned);
                apc.push(r.apc_flown_w / r.apc_planned_w);
                covert = covert.min(r.exact_covert_slot_fraction);
                if let Some(c) = &report.closed_loop {
                    replans += c.replans.len();
                    refused += c.refused;
                    compute.extend(c.replans.iter().map(|x| x.compute_s));
                }
            }
            let mean_of = |x: &[f64]| x.iter().sum::<f64>() / x.len().max(1) as f64;
            let least = |x: &[f64]| x.iter().cloned().fold(f64::INFINITY, f64::min);
            let loop_cols = if replan.is_some() {
                format!(
                    "{replans} ({refused}) | {:.2}, {:.2}",
                    mean_of(&compute),
                    compute.iter().cloned().fold(0.0, f64::max)
                )
            } else {
                "– | –".into()
            };
            println!(
                "| {mean} | {gust} | {label} | {:.1} | {:.4} | {err:.3} | {violations} | {:.1}, {:.1} | {:.4}, {:.4} | {:.4} | {:.1} % | {loop_cols} |",
                p.metrics.maee,
                p.metrics.maee / open.metrics.maee,
                mean_of(&flown),
                least(&flown),
                mean_of(&ratios),
                least(&ratios),
                mean_of(&apc),
                100.0 * covert
            );
        }
    }
    Ok(())
}

/// The scene file with its design wind set (the text's own `[mission]` table gains the key).
fn with_design_wind(text: &str, path: &Path, w: &DesignWind) -> Result<String, Box<dyn std::error::Error>> {
    let key = format!(
        "[mission]\ndesign_wind = {{ mean_mps = [{:?}, {:?}, {:?}], gust_std_mps = {:?}, drag_per_s = {:?} }}\n",
        w.mean_mps[0], w.mean_mps[1], w.mean_mps[2], w.gust_std_mps, w.drag_per_s
    );
    if !text.contains("[mission]\n") {
        return Err(format!("{}: no [mission] table", path.display()).into());
    }
    Ok(text.replacen("[mission]\n", &key, 1))
}
