//! Whether the slot averages of covertness are resolved: `verify`'s S positions per slot
//! (C7s, `simulation.slot_samples`) and the twin's physics steps per slot
//! (`simulation.physics_substeps`), each against a fine reference, on one plan.
//!
//!     cargo run --release --example slot_convergence -- scenes/paper.toml PLAN.json
//!
//! Prints, per S, C7s's worst relative shortfall and the largest error of any (slot, Willie)'s
//! slot-averaged ζ* (in units of ε) against S = 1001; per substep count, the twin's least
//! slot-averaged exact ζ*, its covert-slot fraction and the same error against 160 substeps.

use std::path::PathBuf;

use covert_twin::links::{Judging, SlotAverage};
use covert_twin::plan::{slot_path, Plan};
use covert_twin::twin::{self, flight, link, Options};
use covert_twin::{verify, Scene};

/// Every (slot, Willie)'s 1 − ζ* = p_a⟨|h̃|²A⟩/(p̂_j⟨g⟩) of the slot's mean powers, exact
/// array factor, in units of ε.
fn ratios(scene: &Scene, plan: &Plan, averages: &[SlotAverage]) -> Vec<f64> {
    let mut out = Vec::new();
    for (s, a) in plan.slots.iter().zip(averages) {
        for m in (0..scene.ues.len()).filter(|&m| m != s.ue) {
            out.push(if a.jam[m] > 0.0 {
                s.p_a * a.leak_exact[m] / (s.p_j_hat * a.jam[m]) / scene.epsilon
            } else {
                f64::INFINITY
            });
        }
    }
    out
}

/// The largest difference between two lists of 1 − ζ* (in units of ε; finite entries).
fn worst_error(a: &[f64], reference: &[f64]) -> f64 {
    a.iter()
        .zip(reference)
        .filter(|(x, r)| x.is_finite() && r.is_finite())
        .map(|(x, r)| (x - r).abs())
        .fold(0.0, f64::max)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (scene, _) = Scene::load(&PathBuf::from(args.next().unwrap_or_else(|| "scenes/paper.toml".into())))?;
    let plan = Plan::from_json(&std::fs::read_to_string(args.next().ok_or("give a plan.json")?)?)?;
    let covertness = plan.solver.covertness;
    println!(
        "scene {}, plan {:?} {:?} covert over {:?}, mAEE {:.1} bits/J\n",
        scene.name, plan.scheme, covertness, plan.solver.covert_over, plan.metrics.maee
    );

    let planned = |samples: usize| -> Vec<SlotAverage> {
        (0..plan.slots.len())
            .map(|n| {
                SlotAverage::over(
                    &scene,
                    &plan.slots[n].irs_phases,
                    plan.slots[n].ue,
                    &slot_path(scene.velocities_before(), &plan.slots, n, scene.slot_s, samples),
                )
            })
            .collect()
    };
    let reference = ratios(&scene, &plan, &planned(1001));
    println!("verify: S positions per slot on the plan's path\n");
    println!("| S | C7s worst shortfall (relative to ε) | worst error of a slot-averaged ζ* vs S = 1001 (in ε) |");
    println!("|---:|---:|---:|");
    for samples in [3, 5, 11, 21, 41, 101] {
        let v = verify::check_slots_with(
            &scene,
            &plan.slots,
            Judging { covertness, margin_m: 0.0, spread: None },
            verify::OverSlot::Required { samples },
        );
        let c7s =
            v.checks.iter().find(|c| c.name == "C7s covertness (slot average)").map_or(f64::NAN, |c| c.worst_relative);
        println!(
            "| {samples} | {c7s:.3e} | {:.3e} |",
            worst_error(&ratios(&scene, &plan, &planned(samples)), &reference)
        );
    }

    println!("\ntwin: physics steps per slot (the flown path, phases held)\n");
    let flown = |substeps: usize| -> (Vec<SlotAverage>, Scene) {
        let mut s = scene.clone();
        s.simulation.physics_substeps = substeps;
        let (f, _) = flight::fly(&s, &plan);
        ((0..plan.slots.len()).map(|n| link::flown_average(&s, &plan.slots[n], &f, n)).collect(), s)
    };
    let (fine, _) = flown(160);
    let fine = ratios(&scene, &plan, &fine);
    println!("| substeps | least slot-averaged exact ζ* | slots with it < 1 − ε | worst error of a slot-averaged ζ* vs 160 substeps (in ε) |");
    println!("|---:|---:|---:|---:|");
    for substeps in [10, 20, 40, 80] {
        let (averages, s) = flown(substeps);
        let (report, _) =
            twin::simulate(&s, &plan, Options { trials: Some(2), allow_violations: true, ..Options::default() })?;
        let short =
            report.slots.iter().filter(|r| r.willies.iter().any(|w| w.zeta_exact < 1.0 - scene.epsilon)).count();
        println!(
            "| {substeps} | {:.6} | {short} of {} | {:.3e} |",
            report.summary.min_zeta_exact,
            scene.slots,
            worst_error(&ratios(&scene, &plan, &averages), &fine)
        );
    }
    Ok(())
}
