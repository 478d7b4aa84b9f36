//! Times the beam block's Algorithm 1 on single slots, with the SDR solved by the Hermitian
//! interior-point method (the planner's) and by clarabel's PSD cone (the reference), and
//! compares them: the relaxation's objective, the slot's objective (both relative, above 0
//! where the Hermitian IPM's is the higher) and the chosen phases (up to their common
//! rotation). The slots are a scene's initial point, or a plan's.
//!
//!     cargo run --release --example bench_sdr -- scenes/paper.toml [count|all] [bound|exact] [plan.json]

use std::time::Instant;

use covert_twin::plan::{BeamSlot, Plan};
use covert_twin::planner::blocks::sdr::{self, SlotObjective};
use covert_twin::planner::sca::Outcome;
use covert_twin::planner::starts::circles;
use covert_twin::settings::Covertness;
use covert_twin::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (scene, mut solver) =
        Scene::load(std::path::Path::new(&args.next().unwrap_or_else(|| "scenes/paper.toml".into())))?;
    let count = args.next().unwrap_or_else(|| "3".into());
    if args.next().as_deref() == Some("exact") {
        solver.covertness = Covertness::Exact;
    }
    let slots = match args.next() {
        Some(path) => Plan::from_json(&std::fs::read_to_string(&path)?)?.slots,
        None => circles::initial_point(&scene, &solver)?.1,
    };
    let count = if count == "all" { slots.len() } else { count.parse()? };
    println!(
        "L = {}, covertness {:?}, {} of {} slots",
        scene.irs.elements(),
        solver.covertness,
        count.min(slots.len()),
        slots.len()
    );
    println!("| slot | Hermitian s | clarabel s | solves | IPM iterations | steps | extraction | objective | relaxation Δ | objective Δ | phases Δ rad |");
    println!("|---:|---:|---:|---|---|---|---|---:|---:|---:|---:|");
    let step = (slots.len() / count.max(1)).max(1);
    let (mut time, mut worst) = ([0.0; 2], [0.0_f64; 3]);
    for n in (0..slots.len()).step_by(step).take(count) {
        let run = |relax: sdr::Relax| -> (f64, Outcome, Vec<f64>, BeamSlot) {
            let mut outcome = Outcome::default();
            let t = Instant::now();
            let (phases, report) = sdr::slot_with(&scene, &solver, &slots, n, &mut outcome, relax);
            (t.elapsed().as_secs_f64(), outcome, phases, report)
        };
        let (th, oh, ph, rh) = run(SlotObjective::relax);
        let (tc, oc, pc, rc) = run(SlotObjective::relax_clarabel);
        // Signed: above 0 where the Hermitian IPM's is the higher.
        let relative = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => a / b - 1.0,
            _ => f64::NAN,
        };
        let d = [
            relative(rh.sdr_objective, rc.sdr_objective),
            relative(Some(rh.objective), Some(rc.objective)),
            sdr::phase_distance(&ph, &pc),
        ];
        for (w, x) in worst.iter_mut().zip(d) {
            *w = w.max(x.abs());
        }
        time[0] += th;
        time[1] += tc;
        println!(
            "| {n} | {th:.3} | {tc:.2} | {} / {} | {} / {} | {} / {} | {:?} / {:?} | {:.6e} | {:.1e} | {:.1e} | {:.1e} |",
            oh.solves, oc.solves, oh.ipm_iterations, oc.ipm_iterations, rh.steps, rc.steps, rh.extraction, rc.extraction, rh.objective, d[0], d[1], d[2]
        );
    }
    println!("\ntotal: Hermitian {:.2} s, clarabel {:.1} s; largest relative |Δ| of the relaxation {:.1e}, of the slot's objective {:.1e}; phases {:.1e} rad", time[0], time[1], worst[0], worst[1], worst[2]);
    Ok(())
}
