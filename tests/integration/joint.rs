//! The joint trajectory–power blocks and the multi-start planner: every bound is restrictive
//! and tight at the local point, checked numerically; a scene whose paper circle cannot be
//! flown still plans; the plan does not depend on the thread count.

use crate::common;

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use common::{root, small_scene, small_scene_text};
use covert_twin::links::Judging;
use covert_twin::plan::{self, metrics, Scheme, Slot};
use covert_twin::planner::blocks::trajectory_joint::{sigmoid, softplus, tangent};
use covert_twin::planner::blocks::{trajectory_joint, trajectory_paper};
use covert_twin::planner::{self, starts, starts::circles};
use covert_twin::scene::Craft;
use covert_twin::settings::{BlockForm, Covertness, SolverSettings};
use covert_twin::verify;
use covert_twin::Scene;

fn assert_feasible(scene: &Scene, solver: &SolverSettings, slots: &[Slot], what: &str) {
    if let Some(c) = verify::check_slots(scene, solver, slots).failures().next() {
        panic!("{what}: {} violated by {:.3e} at slot {:?}", c.name, c.worst_relative, c.slot);
    }
}

#[test]
fn path_exponent_tangent_bounds_phi_from_above() {
    let (scene, _) = small_scene(0.01);
    let phi = scene.radio.propagation.path_exponent();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..10_000 {
        let d0 = rng.random_range(1.0..600.0);
        let d = rng.random_range(0.5..1200.0);
        let above = tangent(&phi, d0, d / 100.0).value(&[]);
        assert!(phi.value(d) <= above + 1e-12 * above.abs(), "φ({d}) above its tangent at {d0}");
        let at = tangent(&phi, d0, d0 / 100.0).value(&[]);
        assert!((at - phi.value(d0)).abs() <= 1e-12 * at.abs().max(1.0), "tangent not tight at {d0}");
    }
}

#[test]
fn softplus_tangent_is_a_global_lower_bound() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for _ in 0..10_000 {
        let s0: f64 = rng.random_range(-40.0..40.0);
        let s: f64 = rng.random_range(-60.0..60.0);
        let lin = softplus(s0) + sigmoid(s0) * (s - s0);
        assert!(lin <= softplus(s) + 1e-12 * softplus(s).max(1.0), "tangent at {s0} above ln(1+e^s) at {s}");
        // ln(1 + e^s) ≥ max(0, s), and the derivative is the logistic function.
        assert!(softplus(s0) >= s0.max(0.0) && softplus(s0) <= s0.max(0.0) + std::f64::consts::LN_2 + 1e-15);
        let h = 1e-6;
        let numeric = (softplus(s0 + h) - softplus(s0 - h)) / (2.0 * h);
        assert!((numeric - sigmoid(s0)).abs() <= 1e-6, "σ({s0}) = {} vs {numeric}", sigmoid(s0));
    }
}

/// A random local point: the IFTR circles with every interior slot nudged and the powers
/// scaled, kept only where it stays feasible.
fn perturbed_start(scene: &Scene, solver: &SolverSettings, seed: u64) -> Vec<Slot> {
    let base = circles::initial_slots(scene, solver).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let scale: f64 = rng.random_range(0.3..1.0);
    let mut slots = base.clone();
    for s in &mut slots {
        s.p_a *= scale;
        s.p_j_hat *= rng.random_range(0.8..1.0);
    }
    // Keep powers covert (lowering p_a is restrictive).
    covert_twin::planner::blocks::flight::clip_to_covert_cap(scene, solver, &mut slots);
    assert_feasible(scene, solver, &slots, "perturbed start");
    slots
}

/// Every joint step is feasible for the true constraints, its true mAEE is at least the value
/// the convex program promised (all bounds restrictive), and with a vanishing trust region the
/// promise equals the local point's true mAEE (all bounds tight there).
#[test]
fn joint_steps_are_restrictive_and_tight() {
    let (scene, solver) = small_scene(0.01);
    for seed in 0..3 {
        let start = perturbed_start(&scene, &solver, seed);
        let here = metrics(&scene, solver.objective_over, &start).maee;
        for craft in [Craft::Uirs, Craft::Ucj] {
            for trust in [40.0, 5.0] {
                let (next, stats) = trajectory_joint::step(&scene, &solver, &start, craft, trust).unwrap();
                assert_feasible(&scene, &solver, &next, "joint step");
                let promised = stats.objective * 1e4; // Mb/s per 100 W → bits/J
                let truth = metrics(&scene, solver.objective_over, &next).maee;
                assert!(
                    truth >= promised * (1.0 - 1e-6),
                    "{craft:?} seed {seed}: true {truth} below promised {promised}"
                );
                assert!(
                    promised >= here * (1.0 - 1e-6),
                    "{craft:?} seed {seed}: the local point is not feasible for the step ({promised} < {here})"
                );
            }
            let (_, stats) = trajectory_joint::step(&scene, &solver, &start, craft, 1e-4).unwrap();
            let promised = stats.objective * 1e4;
            // (A trust region of 10⁻⁴ m, and 2.5·10⁻⁶ on the log-powers, still gains ~10⁻⁵.)
            assert!((promised - here).abs() <= 1e-4 * here, "{craft:?} seed {seed}: not tight: {promised} vs {here}");
        }
    }
}

/// Issue 17: the raw solution of every trajectory step (the paper's and the joint form, under
/// the bound and the exact leakage, for both UAVs), before any clipping, meets the planner's
/// worst-case covertness over the slot's reach (C7r) and the true covertness of each slot's
/// mean powers over its motion (C7s), and its true mAEE is at least the program's promise.
/// Under the bound the local point is feasible for the step (the promise reaches it).
#[test]
fn issue_17_raw_trajectory_steps_are_slot_covert_and_keep_their_promise() {
    for covertness in [Covertness::Bound, Covertness::Exact] {
        for blocks in [BlockForm::Paper, BlockForm::Joint] {
            let (scene, mut solver) = small_scene(0.01);
            solver.covertness = covertness;
            solver.blocks = blocks;
            // Lemmas 2 and 3 bound the waypoint objective from below. Over the slot's mean the
            // blocks take Bob's drift at the local point (`planner::drift`), a first-order
            // model rather than a bound, and the acceptance rule judges each step instead.
            solver.objective_over = covert_twin::settings::ObjectiveOver::Waypoint;
            let mut solved = 0;
            for seed in 0..2 {
                let start = perturbed_start(&scene, &solver, seed);
                let here = metrics(&scene, solver.objective_over, &start).maee;
                for craft in [Craft::Uirs, Craft::Ucj] {
                    for trust in [40.0, 5.0, 0.5] {
                        let step = match blocks {
                            BlockForm::Paper => trajectory_paper::step,
                            BlockForm::Joint => trajectory_joint::step,
                        };
                        let what = format!("{covertness:?} {blocks:?} {craft:?} seed {seed} trust {trust}");
                        // The paper's UIRS step holds p_a, which the exact leakage's bound over a
                        // trust region may not allow: an infeasible program proposes nothing.
                        let Ok((raw, stats)) = step(&scene, &solver, &start, craft, trust) else {
                            assert!(
                                blocks == BlockForm::Paper && covertness == Covertness::Exact && craft == Craft::Uirs,
                                "{what}: the step failed"
                            );
                            continue;
                        };
                        solved += 1;
                        assert_feasible(&scene, &solver, &raw, &what);
                        let over_slot = verify::check_slots_with(
                            &scene,
                            &raw,
                            Judging { covertness, margin_m: 0.0, spread: None },
                            verify::OverSlot::Required { samples: 11 },
                        );
                        let c7s = over_slot.checks.iter().find(|c| c.name == "C7s covertness (slot average)").unwrap();
                        assert!(
                            c7s.worst_relative <= 1e-6,
                            "{what}: C7s {:e} at slot {:?}",
                            c7s.worst_relative,
                            c7s.slot
                        );
                        let promised = stats.objective * 1e4; // Mb/s per 100 W → bits/J
                        let truth = metrics(&scene, solver.objective_over, &raw).maee;
                        assert!(truth >= promised * (1.0 - 1e-6), "{what}: true {truth} below promised {promised}");
                        if covertness == Covertness::Bound {
                            assert!(
                                promised >= here * (1.0 - 1e-6),
                                "{what}: the local point is not feasible for the step ({promised} < {here})"
                            );
                        }
                    }
                }
            }
            assert!(solved >= 8, "{covertness:?} {blocks:?}: {solved} steps solved");
        }
    }
}

#[test]
fn joint_blocks_beat_the_paper_blocks_on_the_small_scene() {
    let (scene, mut solver) = small_scene(0.01);
    solver.starts = 1;
    solver.blocks = BlockForm::Paper;
    let paper = planner::plan(&scene, &solver, Scheme::Jtcd, &mut []).unwrap();
    solver.blocks = BlockForm::Joint;
    let joint = planner::plan(&scene, &solver, Scheme::Jtcd, &mut []).unwrap();
    assert!(verify::verify(&scene, &joint).passed);
    assert!(joint.metrics.maee >= paper.metrics.maee, "joint {} < paper {}", joint.metrics.maee, paper.metrics.maee);
}

/// The issue's example: T = 20 s, v_max = 20 m/s, the UIRS 72 m from the AP. One lap of the
/// paper's circle needs 22.7 m/s; the planner flies a smaller lap instead.
#[test]
fn a_scene_whose_circle_is_unflyable_plans() {
    let text = std::fs::read_to_string(root().join("scenes/paper.toml"))
        .unwrap()
        .replace("duration_s = 30.0", "duration_s = 20.0")
        .replace("v_max_mps = 25.0", "v_max_mps = 20.0")
        .replace("start_m = [100.0, 0.0, 50.0]", "start_m = [72.0, 0.0, 50.0]")
        .replace("start_m = [80.0, 0.0, 50.0]", "start_m = [52.0, 0.0, 50.0]");
    let (scene, mut solver) = Scene::from_toml_str(&text, Path::new("unflyable.toml")).unwrap();
    solver.starts = 2;
    let slots = circles::initial_slots(&scene, &solver).unwrap();
    assert_feasible(&scene, &solver, &slots, "flyable lap");
    let p = planner::plan(&scene, &solver, Scheme::Cd, &mut []).unwrap();
    assert!(verify::verify(&scene, &p).passed);
    assert!(p.metrics.maee > 0.0);
}

#[test]
fn tour_starts_are_feasible_and_serve_every_ue() {
    let (scene, solver) = small_scene(0.01);
    let points = starts::initial_points(&scene, &solver, 4).unwrap();
    assert_eq!(points.len(), 4);
    assert!(points.iter().filter(|s| s.slots.is_ok()).count() >= 2, "too few tours fly");
    for s in points {
        if let Ok(slots) = s.slots {
            assert_feasible(&scene, &solver, &slots, &s.label);
            for k in 0..scene.ues.len() {
                assert!(slots.iter().any(|x| x.ue == k), "{}: UE {k} has no slot", s.label);
            }
        }
    }
}

#[test]
fn one_and_two_threads_give_the_same_plan() {
    let (scene, mut solver) = Scene::from_toml_str(&small_scene_text(0.01), Path::new("small.toml")).unwrap();
    solver.starts = 3;
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| planner::plan(&scene, &solver, Scheme::Jtcd, &mut []).unwrap())
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.slots, two.slots);
    assert_eq!(one.start, two.start);
    assert_eq!(one.metrics, two.metrics);
    let maee = |p: &plan::Plan| p.starts.iter().map(|s| s.maee).collect::<Vec<_>>();
    assert_eq!(maee(&one), maee(&two));
    // The winner is the best start, and no start's history decreases.
    let best = one.starts.iter().filter_map(|s| s.maee).fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(one.metrics.maee, best);
    for w in one.history.windows(2) {
        assert!(w[1].maee >= w[0].maee);
    }
}

/// The race stops only starts that trail (slowed down, or hopelessly behind), each keeps a valid plan that
/// loses, the plan is the same on one thread and two (the race looks at every start at the
/// same outer iteration), and it is the plan of every start run to its end. Regression (issue 18): a
/// first rule, on the gap to the leader alone, stopped CD's start 1 on paper_eps003 after one
/// iteration at 21 % of the leader, and it would have won the next (64 167 against 54 556
/// bits/J).
#[test]
fn issue_18_the_race_keeps_a_start_still_climbing_and_gives_the_same_plan() {
    let (scene, mut solver) = Scene::load(&root().join("scenes/paper_eps003.toml")).unwrap();
    // The plans of the regression: covert over the slot's ball (the default before format 4),
    // where the race stops a start.
    solver.covert_over = covert_twin::settings::CovertOver::Slot;
    let run = |solver: &SolverSettings, threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| planner::plan(&scene, solver, Scheme::Cd, &mut []).unwrap())
    };
    let (one, two) = (run(&solver, 1), run(&solver, 2));
    assert_eq!(one.slots, two.slots);
    let record =
        |p: &plan::Plan| p.starts.iter().map(|s| (s.maee, s.raced_out, s.outer_iterations)).collect::<Vec<_>>();
    assert_eq!(record(&one), record(&two));
    let raced: Vec<_> = one.starts.iter().filter(|s| s.raced_out.is_some()).collect();
    assert!(!raced.is_empty(), "{:?}", record(&one));
    for s in &raced {
        assert!(
            s.maee.unwrap() * (1.0 + solver.race_margin) < one.metrics.maee,
            "start {} was stopped at {:?}, the plan has {}",
            s.index,
            s.maee,
            one.metrics.maee
        );
        assert_eq!(s.outer_iterations, s.raced_out.unwrap());
    }
    assert!(verify::verify(&scene, &one).passed);
    solver.race = false;
    let full = run(&solver, 2);
    assert!(full.starts.iter().all(|s| s.raced_out.is_none()));
    assert_eq!((full.start, full.metrics.maee), (one.start, one.metrics.maee));
    assert!(one.metrics.maee > 60_000.0, "{}", one.metrics.maee);
}

/// Regression (issue 8): the twin flies the last slot on to N·δt, past the last knot, and a tour start
/// once brought the UAVs 8.9 m apart there (D_s = 10 m) with no planner constraint to see it.
#[test]
fn issue_8_last_slot_end_keeps_the_safety_distance() {
    let (scene, solver) = small_scene(0.01);
    let p = planner::plan(&scene, &solver, Scheme::Jtcd, &mut []).unwrap();
    let last = p.slots.last().unwrap();
    let end = (last.q_r() + last.v_r() * scene.slot_s) - (last.q_j() + last.v_j() * scene.slot_s);
    assert!(end.norm() >= scene.safety_distance_m, "{} m apart at the mission's end", end.norm());
    for s in starts::initial_points(&scene, &solver, 4).unwrap().into_iter().filter_map(|s| s.slots.ok()) {
        let last = s.last().unwrap();
        let end = (last.q_r() + last.v_r() * scene.slot_s) - (last.q_j() + last.v_j() * scene.slot_s);
        assert!(end.norm() >= scene.safety_distance_m);
    }
}

/// The small scene with `k` UEs drawn in its annulus (more than the active set's threshold).
fn many_ues_scene(k: usize) -> (Scene, SolverSettings) {
    let text = small_scene_text(0.01);
    let (start, end) = (text.find("positions_m = [").unwrap(), text.find("]\n\n[uirs]").unwrap() + 1);
    let text = format!(
        "{}count = {k}\ninner_radius_m = 60.0\nouter_radius_m = 200.0\nseed = 3{}",
        &text[..start],
        &text[end..]
    );
    Scene::from_toml_str(&text, Path::new("many_ues.toml")).unwrap()
}

/// With many Willies a slot takes its covertness rows as an active set (screened, then the
/// rows a solution breaks, solved again): each step reaches the full program's optimum, and
/// its point keeps every true constraint.
#[test]
fn issue_35_active_covertness_rows_reach_the_full_programs_optimum() {
    let (scene, mut solver) = many_ues_scene(24);
    assert!(covert_twin::planner::blocks::flight::screens_rows(&scene));
    let start = perturbed_start(&scene, &solver, 1);
    // The steps solved to a gap well below the 10⁻⁵ compared (a plan's steps stop at 10⁻⁴,
    // where two programs with the same optimum may end 10⁻⁴ apart).
    solver.conic.step_gap_rel = 1e-8;
    for craft in [Craft::Uirs, Craft::Ucj] {
        for trust in [40.0, 10.0, 2.0] {
            let (_, full) = trajectory_joint::step_every_row(&scene, &solver, &start, craft, trust).unwrap();
            // The default first set, and one row a slot, which the rounds must grow.
            for (first, (next, active)) in [
                (8, trajectory_joint::step(&scene, &solver, &start, craft, trust).unwrap()),
                (1, trajectory_joint::step_active(&scene, &solver, &start, craft, trust, 1).unwrap()),
            ] {
                assert!(
                    active.rows < full.rows,
                    "{craft:?} at {trust} m from {first}: the active set left no row out ({} rows)",
                    full.rows
                );
                let gap = (active.objective - full.objective).abs() / full.objective.abs();
                // A reference clarabel solved only to its reduced accuracy is good to ~10⁻⁴.
                let tolerance = if full.almost || active.almost { 1e-4 } else { 1e-5 };
                assert!(
                    gap <= tolerance,
                    "{craft:?} at {trust} m from {first}: active-set optimum {} vs the full program's {} ({gap:.1e}; almost {} {}, iterations {} {})",
                    active.objective,
                    full.objective,
                    active.almost,
                    full.almost,
                    active.iterations,
                    full.iterations
                );
                assert_feasible(&scene, &solver, &next, "active-set step");
            }
            // The paper's blocks leave out only the rows that cannot bind.
            let (next, _) = trajectory_paper::step(&scene, &solver, &start, craft, trust).unwrap();
            assert_feasible(&scene, &solver, &next, "paper step with rows screened");
        }
    }
}
