//! The multi-start planner's initial points on a scene: each UE's best static UIRS and UCJ
//! positions (the tours' targets) and every start's initial mAEE.
//!
//!     cargo run --release --example starts -- scenes/paper.toml [count]

use std::path::PathBuf;

use covert_twin::plan::{metrics, slot_rate_on};
use covert_twin::planner::starts;
use covert_twin::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(args.next().unwrap_or_else(|| "scenes/paper.toml".into()));
    let count: usize = args.next().map(|c| c.parse()).transpose()?.unwrap_or(8);
    let (scene, solver) = Scene::load(&path)?;
    println!("| UE | UE position m | best UIRS m | best UCJ m | SINR at the covert cap | rate Mb/s |");
    println!("|---:|---|---|---|---:|---:|");
    for (k, b) in starts::best_positions(&scene).iter().enumerate() {
        let u = scene.ues[k];
        println!(
            "| {k} | ({:.1}, {:.1}) | ({:.1}, {:.1}) | ({:.1}, {:.1}) | {:.3} | {:.1} |",
            u.x,
            u.y,
            b.q_r.x,
            b.q_r.y,
            b.q_j.x,
            b.q_j.y,
            b.sinr,
            scene.radio.bandwidth_hz * b.sinr.ln_1p() / std::f64::consts::LN_2 / 1e6
        );
        if std::env::var_os("STARTS_DEBUG").is_some() {
            for d in [0.0, 1.0, 3.0] {
                let caps: Vec<f64> = [(d, 0.0), (-d, 0.0), (0.0, d), (0.0, -d)]
                    .iter()
                    .map(|&(x, y)| {
                        covert_twin::planner::starts::circles::serving_cap(
                            &scene,
                            &solver,
                            &b.q_r,
                            &(b.q_j + nalgebra::Vector3::new(x, y, 0.0)),
                            k,
                        )
                    })
                    .collect();
                eprintln!("UE {k}: UCJ moved {d} m: caps {caps:?}");
            }
        }
    }
    if !scene.buildings.is_empty() {
        let windows = covert_twin::windows::Windows::of(&scene, &solver);
        println!("\n| UE | windows | verdict | serving pairs: UIRS m, UCJ m, SINR |\n|---:|---:|---|---|");
        for (k, reach) in windows.reach(&scene).iter().enumerate() {
            let hubs = [[scene.uirs.start.xy(), scene.ucj.start.xy()]];
            let pairs = windows.pairs(&scene, &solver, k, 3, 20.0, &hubs);
            let text: Vec<String> = pairs
                .iter()
                .map(|p| format!("({:.1}, {:.1}), ({:.1}, {:.1}), {:.3e}", p.q_r.x, p.q_r.y, p.q_j.x, p.q_j.y, p.sinr))
                .collect();
            println!("| {k} | {} | {reach:?} | {} |", windows.of_ue[k].len(), text.join("; "));
        }
        for t in starts::windows::tours(&scene, &solver, 4) {
            use covert_twin::planner::starts::Start;
            let label = t.label();
            match starts::make(&scene, &solver, &t).slots {
                Ok(slots) => {
                    let live: Vec<usize> = (0..scene.ues.len())
                        .map(|k| {
                            (0..slots.len())
                                .filter(|&n| {
                                    slots[n].ue == k && slot_rate_on(&scene, solver.objective_over, &slots, n) > 0.0
                                })
                                .count()
                        })
                        .collect();
                    let m = metrics(&scene, solver.objective_over, &slots);
                    println!(
                        "{label}: initial mAEE {:.1} bits/J (worst UE {}), slots carrying rate per UE {live:?}",
                        m.maee, m.worst_ue
                    );
                    if std::env::var_os("STARTS_DEBUG").is_some() {
                        let best: Vec<String> = (0..scene.ues.len())
                            .map(|k| {
                                let r = (0..slots.len())
                                    .filter(|&n| slots[n].ue == k)
                                    .map(|n| slot_rate_on(&scene, solver.objective_over, &slots, n))
                                    .fold(0.0, f64::max);
                                format!("{r:.2e}")
                            })
                            .collect();
                        eprintln!("  {label}: best slot rate per UE (b/s) {best:?}");
                    }
                }
                Err(e) => println!("{label}: {e}"),
            }
        }
    }
    println!();
    for s in starts::initial_points(&scene, &solver, count)? {
        match s.slots {
            Ok(slots) => {
                // Slots that carry rate, per UE: a UE with none makes mAEE 0 (a city's shadows).
                if std::env::var_os("STARTS_DEBUG").is_some() {
                    let best = starts::best_positions(&scene);
                    for (n, x) in slots.iter().enumerate().step_by(10) {
                        let g = covert_twin::links::SlotGains::with_phases(
                            &scene,
                            &x.q_r(),
                            &x.q_j(),
                            &x.irs_phases,
                            covert_twin::links::Judging::of(&solver),
                        );
                        eprintln!(
                            "slot {n} ue {} dr {:.1} dj {:.1} p_a {:.3e} cascaded {:.2e} cap {:.3e} blocked {:?}",
                            x.ue,
                            (x.q_r() - best[x.ue].q_r).norm(),
                            (x.q_j() - best[x.ue].q_j).norm(),
                            x.p_a,
                            g.cascaded[x.ue],
                            g.covert_cap(&scene, x.ue),
                            g.blocked
                        );
                    }
                }
                let live: Vec<usize> = (0..scene.ues.len())
                    .map(|k| {
                        (0..slots.len())
                            .filter(|&n| {
                                slots[n].ue == k && slot_rate_on(&scene, solver.objective_over, &slots, n) > 0.0
                            })
                            .count()
                    })
                    .collect();
                println!(
                    "{}: initial mAEE {:.1} bits/J, slots carrying rate per UE {live:?}",
                    s.label,
                    metrics(&scene, solver.objective_over, &slots).maee
                )
            }
            Err(e) => println!("{}: {e}", s.label),
        }
    }
    Ok(())
}
