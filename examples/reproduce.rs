//! Reproduces Section V's comparison: every scheme on the given scenes, each plan verified,
//! with mAEE, mACT, APC, outer iterations, wall time, and how far the trajectories moved
//! from the initial circles. Prints Markdown; exits non-zero if a plan fails `verify`, a
//! history decreases, or the schemes are out of order (JTCD ≥ CD ≥ IFTR, TD ≥ IFTR).
//!
//!     cargo run --release --example reproduce -- scenes/paper.toml scenes/paper_eps003.toml

use std::path::PathBuf;
use std::process::ExitCode;

use covert_twin::plan::{self, init, verify, Scheme};
use covert_twin::Scene;

fn main() -> ExitCode {
    let paths: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    let paths = if paths.is_empty() { vec!["scenes/paper.toml".into(), "scenes/paper_eps003.toml".into()] } else { paths };
    let mut failures = Vec::new();
    for path in &paths {
        let scene = match Scene::load(path) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        };
        println!("### {} (ε = {})\n", scene.name, scene.epsilon);
        println!("| scheme | mAEE bits/J | × IFTR | mACT Mb/s | APC W | outer it. | SCA steps P4/P5 | wall s | clarabel s | UIRS moved max/mean m | UCJ moved max/mean m | verify |");
        println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|");
        let (circle_r, _) = init::circle(&scene, &scene.uirs);
        let (circle_j, _) = init::circle(&scene, &scene.ucj);
        let mut maee = std::collections::HashMap::new();
        let mut iftr = f64::NAN;
        for scheme in [Scheme::Iftr, Scheme::Cd, Scheme::Td, Scheme::Jtcd] {
            let p = match plan::plan(&scene, scheme, &mut []) {
                Ok(p) => p,
                Err(e) => {
                    failures.push(format!("{}/{}: {e}", scene.name, scheme.name()));
                    continue;
                }
            };
            let v = verify::verify(&scene, &p);
            if !v.passed {
                failures.push(format!("{}/{}: verify failed: {:?}", scene.name, scheme.name(), v.failures().map(|c| c.name).collect::<Vec<_>>()));
            }
            if p.history.windows(2).any(|w| w[1].maee < w[0].maee) {
                failures.push(format!("{}/{}: mAEE history decreased", scene.name, scheme.name()));
            }
            if scheme == Scheme::Iftr {
                iftr = p.metrics.maee;
            }
            let moved = |circle: &[nalgebra::Vector3<f64>], pick: fn(&plan::Slot) -> [f64; 3]| {
                let d: Vec<f64> = p.slots.iter().zip(circle).map(|(s, c)| (nalgebra::Vector3::from(pick(s)) - c).xy().norm()).collect();
                (d.iter().copied().fold(0.0, f64::max), d.iter().sum::<f64>() / d.len() as f64)
            };
            let (rmax, rmean) = moved(&circle_r, |s| s.q_r);
            let (jmax, jmean) = moved(&circle_j, |s| s.q_j);
            let solver: f64 = p.history.iter().map(|h| h.solver_s()).sum();
            let steps_j: usize = p.history.iter().map(|h| h.sca_steps(plan::Block::Ucj)).sum();
            let steps_r: usize = p.history.iter().map(|h| h.sca_steps(plan::Block::Uirs)).sum();
            println!(
                "| {} | {:.1} | {:.2} | {:.3} | {:.2} | {} | {}/{} | {:.2} | {:.2} | {:.1} / {:.1} | {:.1} / {:.1} | {} |",
                scheme.name().to_uppercase(),
                p.metrics.maee,
                p.metrics.maee / iftr,
                p.metrics.mact_bps / 1e6,
                p.metrics.apc_w,
                p.history.len() - 1,
                steps_j,
                steps_r,
                p.wall_s,
                solver,
                rmax,
                rmean,
                jmax,
                jmean,
                if v.passed { "passed" } else { "FAILED" }
            );
            maee.insert(scheme, p.metrics.maee);
        }
        println!();
        let get = |s| maee.get(&s).copied().unwrap_or(f64::NAN);
        let ordered = get(Scheme::Jtcd) >= get(Scheme::Cd) && get(Scheme::Cd) >= get(Scheme::Iftr) && get(Scheme::Td) >= get(Scheme::Iftr);
        if !ordered {
            failures.push(format!("{}: schemes out of order", scene.name));
        }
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
