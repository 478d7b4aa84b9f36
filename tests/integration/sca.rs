//! The one SCA loop (`planner::sca::run`) and its acceptance rule, with hand-made steps whose
//! outcome is known: a better but infeasible step is rejected and the trust region shrinks
//! until it collapses; feasible better steps are kept, grow the trust region and stop at the
//! tolerance; failed solves and the step cap end the loop with their own termination.

use crate::common;

use common::small_scene;
use covert_twin::conic::SolveStats;
use covert_twin::plan::{metrics, BlockKind, Slot, Termination};
use covert_twin::planner::blocks::power;
use covert_twin::planner::sca::{self, Failed, Loop, TrustRegion};
use covert_twin::planner::starts::circles;
use covert_twin::planner::PlanError;
use covert_twin::settings::SolverSettings;
use covert_twin::Scene;

/// The circles with p_a at the covert cap (the power block's point).
fn at_cap(scene: &Scene, solver: &SolverSettings) -> Vec<Slot> {
    power::optimise(scene, solver, &circles::initial_slots(scene, solver).unwrap()).unwrap().0
}

fn scaled(slots: &[Slot], factor: f64) -> Vec<Slot> {
    slots.iter().map(|s| Slot { p_a: s.p_a * factor, ..s.clone() }).collect()
}

fn trust() -> TrustRegion {
    TrustRegion { initial: 8.0, max: 20.0, min: 1.0, grow: 1.5, shrink: 0.5 }
}

#[test]
fn a_better_but_infeasible_step_is_rejected_until_the_trust_region_collapses() {
    let (scene, solver) = small_scene(0.01);
    let start = at_cap(&scene, &solver);
    let before = metrics(&scene, solver.objective_over, &start).maee;
    // 10 % above the cap everywhere: a higher mAEE, and covertness broken.
    let louder = scaled(&start, 1.1);
    assert!(metrics(&scene, solver.objective_over, &louder).maee > before);
    assert!(sca::accept(&scene, &solver, before, &louder).is_none());
    let how = Loop { trust: Some(trust()), tolerance: 1e-6, max_steps: 30 };
    let mut asked = Vec::new();
    let (end, outcome) = sca::run(&scene, &solver, &start, how, |_, t| {
        asked.push(t);
        Ok((louder.clone(), SolveStats::default()))
    });
    assert_eq!(end, start, "a rejected step moved the point");
    assert_eq!(outcome.termination, Termination::TrustCollapsed);
    // 8 → 4 → 2 → 1 → 0.5 < 1: four rejected steps, each at half the trust of the one before.
    assert_eq!(asked, vec![8.0, 4.0, 2.0, 1.0]);
    assert!(outcome.steps.iter().all(|s| !s.accepted && s.maee.is_none()));
    assert_eq!(outcome.steps.len(), 4);
}

#[test]
fn feasible_better_steps_are_kept_grow_the_trust_region_and_stop_at_the_tolerance() {
    let (scene, solver) = small_scene(0.01);
    let cap = at_cap(&scene, &solver);
    // From a quarter of the cap, each step doubles p_a up to the cap.
    let start = scaled(&cap, 0.25);
    let how = Loop { trust: Some(trust()), tolerance: 1e-9, max_steps: 30 };
    let mut asked = Vec::new();
    let (end, outcome) = sca::run(&scene, &solver, &start, how, |current, t| {
        asked.push(t);
        let next: Vec<Slot> =
            current.iter().zip(&cap).map(|(s, c)| Slot { p_a: (2.0 * s.p_a).min(c.p_a), ..s.clone() }).collect();
        Ok((next, SolveStats::default()))
    });
    assert_eq!(end, cap, "the loop did not reach the feasible best");
    assert_eq!(outcome.termination, Termination::Converged, "the last step gained nothing");
    // 1/4 → 1/2 → 1 → (no gain): three steps, trust 8, 12, 18 (capped at 20 next).
    assert_eq!(asked, vec![8.0, 12.0, 18.0]);
    let kept: Vec<f64> = outcome.steps.iter().map(|s| s.maee.unwrap()).collect();
    assert!(outcome.steps.iter().all(|s| s.accepted));
    assert!(kept.windows(2).all(|w| w[1] >= w[0]), "{kept:?}");
    assert_eq!(*kept.last().unwrap(), metrics(&scene, solver.objective_over, &cap).maee);
}

#[test]
fn the_step_cap_failed_solves_and_a_missing_trust_region_report_their_termination() {
    let (scene, solver) = small_scene(0.01);
    let cap = at_cap(&scene, &solver);
    let start = scaled(&cap, 0.25);
    let double = |current: &[Slot], _: f64| -> Result<(Vec<Slot>, SolveStats), Failed> {
        Ok((
            scaled(current, 2.0).into_iter().zip(&cap).map(|(s, c)| Slot { p_a: s.p_a.min(c.p_a), ..s }).collect(),
            SolveStats::default(),
        ))
    };
    let (end, outcome) =
        sca::run(&scene, &solver, &start, Loop { trust: Some(trust()), tolerance: 1e-9, max_steps: 1 }, double);
    assert_eq!(outcome.termination, Termination::IterationCap);
    assert_eq!(end, scaled(&cap, 0.5));

    let fail = |_: &[Slot], _: f64| -> Result<(Vec<Slot>, SolveStats), Failed> {
        Err(Failed {
            error: PlanError::Block {
                block: BlockKind::Power,
                slot: None,
                problem: covert_twin::planner::error::BlockProblem::Data("test".into()),
            },
            stats: SolveStats { iterations: 7, ..SolveStats::default() },
        })
    };
    let (end, outcome) =
        sca::run(&scene, &solver, &start, Loop { trust: Some(trust()), tolerance: 1e-9, max_steps: 30 }, fail);
    assert_eq!((end, outcome.termination, outcome.steps.len()), (start.clone(), Termination::SolverFailure, 4));
    assert_eq!((outcome.solves, outcome.ipm_iterations), (4, 28), "a failed solve's cost is counted");
    let (_, outcome) = sca::run(&scene, &solver, &start, Loop { trust: None, tolerance: 1e-9, max_steps: 30 }, fail);
    assert_eq!((outcome.termination, outcome.steps.len()), (Termination::SolverFailure, 1));

    let louder = scaled(&cap, 1.1);
    let (end, outcome) =
        sca::run(&scene, &solver, &cap, Loop { trust: None, tolerance: 1e-9, max_steps: 30 }, |_, _| {
            Ok((louder.clone(), SolveStats::default()))
        });
    assert_eq!((end, outcome.termination, outcome.steps.len()), (cap.clone(), Termination::NoProgress, 1));
}
