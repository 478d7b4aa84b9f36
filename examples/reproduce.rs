//! Reproduces Section V's comparison: every scheme on the given scenes, with the paper's
//! trajectory blocks from the circles, the joint blocks from the circles, and the defaults
//! (joint blocks from every start), each plan verified; mAEE, × IFTR, × CD (the CD of the same
//! planner, and the CD from the winning start), mACT, APC, iterations, solves, wall time and
//! how far the trajectories moved from the initial circles. Prints Markdown; exits non-zero if
//! a plan fails `verify`, a history decreases, or the schemes are out of order (JTCD ≥ CD ≥
//! IFTR, TD ≥ IFTR).
//!
//!     cargo run --release --example reproduce -- scenes/paper.toml scenes/paper_eps003.toml

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::ExitCode;

use covert_twin::plan::{self, Scheme};
use covert_twin::planner::{self, bsca, starts, starts::circles};
use covert_twin::settings::{BlockForm, SolverSettings};
use covert_twin::verify;
use covert_twin::Scene;

fn main() -> ExitCode {
    let paths: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    let paths =
        if paths.is_empty() { vec!["scenes/paper.toml".into(), "scenes/paper_eps003.toml".into()] } else { paths };
    let mut failures = Vec::new();
    for path in &paths {
        let (base, base_solver) = match Scene::load(path) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        };
        println!("### {} (ε = {})\n", base.name, base.epsilon);
        println!("| planner | scheme | mAEE bits/J | × IFTR | × CD | × CD same start | mACT Mb/s | APC W | outer it. | SCA steps P4/P5 | conic solves | wall s | clarabel s | winning start | UIRS moved max/mean m | UCJ moved max/mean m | verify |");
        println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---|");
        let (circle_r, _) = circles::circle(&base, &base.uirs);
        let (circle_j, _) = circles::circle(&base, &base.ucj);
        let configs = [
            ("paper, 1 start", BlockForm::Paper, 1),
            ("joint, 1 start", BlockForm::Joint, 1),
            ("joint, N starts (default)", BlockForm::Joint, base_solver.starts),
        ];
        for (name, blocks, count) in configs {
            let scene = &base;
            let solver = SolverSettings { blocks, starts: count, ..base_solver };
            let mut maee = HashMap::new();
            let tag = format!("{}/{name}", scene.name);
            for scheme in [Scheme::Iftr, Scheme::Cd, Scheme::Td, Scheme::Jtcd] {
                let p = match planner::plan(scene, &solver, scheme, &mut []) {
                    Ok(p) => p,
                    Err(e) => {
                        failures.push(format!("{tag}/{}: {e}", scheme.name()));
                        continue;
                    }
                };
                let v = verify::verify(scene, &p);
                if !v.passed {
                    failures.push(format!(
                        "{tag}/{}: verify failed: {:?}",
                        scheme.name(),
                        v.failures().map(|c| c.name).collect::<Vec<_>>()
                    ));
                }
                if p.history.windows(2).any(|w| w[1].maee < w[0].maee) {
                    failures.push(format!("{tag}/{}: mAEE history decreased", scheme.name()));
                }
                maee.insert(scheme, p.metrics.maee);
                // CD from the start that won (the circles for one start).
                let cd_same = if scheme == Scheme::Cd || scheme == Scheme::Iftr {
                    None
                } else {
                    let points = starts::initial_points(scene, &solver, count).ok();
                    points
                        .map(|mut s| s.swap_remove(p.start))
                        .and_then(|s| s.slots.ok().map(|slots| (slots, s.random_schedule)))
                        .and_then(|(slots, random)| {
                            bsca::run_from(scene, &solver, Scheme::Cd, slots, random, p.start, &|_| {}).ok()
                        })
                        .map(|r| r.2.maee)
                };
                let moved = |circle: &[nalgebra::Vector3<f64>], pick: fn(&plan::Slot) -> [f64; 3]| {
                    let d: Vec<f64> = p
                        .slots
                        .iter()
                        .zip(circle)
                        .map(|(s, c)| (nalgebra::Vector3::from(pick(s)) - c).xy().norm())
                        .collect();
                    (d.iter().copied().fold(0.0, f64::max), d.iter().sum::<f64>() / d.len() as f64)
                };
                let (rmax, rmean) = moved(&circle_r, |s| s.q_r);
                let (jmax, jmean) = moved(&circle_j, |s| s.q_j);
                let solver: f64 = p.starts.iter().map(|s| s.solver_s).sum();
                let solves: usize = p.starts.iter().map(|s| s.conic_solves).sum();
                let steps_j: usize = p.history.iter().map(|h| h.sca_steps(plan::BlockKind::Ucj)).sum();
                let steps_r: usize = p.history.iter().map(|h| h.sca_steps(plan::BlockKind::Uirs)).sum();
                let ratio = |x: Option<f64>| x.map_or("–".to_string(), |x| format!("{:.2}", p.metrics.maee / x));
                println!(
                    "| {name} | {} | {:.1} | {} | {} | {} | {:.3} | {:.2} | {} | {}/{} | {} | {:.2} | {:.2} | {} | {:.1} / {:.1} | {:.1} / {:.1} | {} |",
                    scheme.name().to_uppercase(),
                    p.metrics.maee,
                    ratio(maee.get(&Scheme::Iftr).copied()),
                    if scheme == Scheme::Cd { "1.00".into() } else { ratio(maee.get(&Scheme::Cd).copied()) },
                    ratio(cd_same),
                    p.metrics.mact_bps / 1e6,
                    p.metrics.apc_w,
                    p.history.len() - 1,
                    steps_j,
                    steps_r,
                    solves,
                    p.wall_s,
                    solver.abs(),
                    p.starts[p.start].label,
                    rmax,
                    rmean,
                    jmax,
                    jmean,
                    if v.passed { "passed" } else { "FAILED" }
                );
            }
            let get = |s| maee.get(&s).copied().unwrap_or(f64::NAN);
            let ordered = get(Scheme::Jtcd) >= get(Scheme::Cd)
                && get(Scheme::Cd) >= get(Scheme::Iftr)
                && get(Scheme::Td) >= get(Scheme::Iftr);
            if !ordered {
                failures.push(format!("{tag}: schemes out of order"));
            }
        }
        println!();
    }
    if failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        for f in failures {
            eprintln!("FAILED: {f}");
        }
        ExitCode::FAILURE
    }
}
