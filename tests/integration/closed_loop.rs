//! The closed loop (issue 36): a re-plan of the rest of a mission from the UAVs' state, and
//! the twin that re-plans in flight.

use crate::common;

use std::path::Path;

use common::{small_scene, small_scene_text};
use covert_twin::plan::{metrics, slot_figures, Plan, Scheme};
use covert_twin::planner;
use covert_twin::scene::Replanning;
use covert_twin::twin::closed_loop::{leg_scene, Origin, Why};
use covert_twin::twin::{self, Options};
use covert_twin::verify;
use covert_twin::Scene;
use nalgebra::Vector3;

fn jtcd(scene: &Scene) -> Plan {
    let (_, solver) = small_scene(0.01);
    planner::plan(scene, &solver, Scheme::Jtcd, &mut []).unwrap()
}

/// The leg of `p` from slot `first` with the UAVs at `starts` flying in at `v_before`.
fn leg_of(scene: &Scene, p: &Plan, first: usize, starts: [Vector3<f64>; 2], v_before: [Vector3<f64>; 2]) -> Scene {
    let counted = slot_figures(scene, p.solver.objective_over, &p.slots);
    let spent: f64 = p.slots[..first].iter().map(|s| s.p_a + s.p_j_hat).sum();
    leg_scene(scene, first, &counted, spent, starts, v_before).0
}

/// Where the plan has the UAVs at slot `first`, and the velocities they fly into it at.
fn planned_state(p: &Plan, first: usize) -> ([Vector3<f64>; 2], [Vector3<f64>; 2]) {
    let (s, before) = (&p.slots[first], &p.slots[first - 1]);
    ([s.q_r(), s.q_j()], [before.v_r(), before.v_j()])
}

/// A leg counts the whole mission: the plan's own slots for the leg give the plan's metrics,
/// and a re-plan from the state the plan expected starts from the plan itself and ends where
/// it was, to the outer loop's tolerance.
#[test]
fn issue_36_a_replan_from_the_planned_state_reproduces_the_rest_of_the_plan() {
    let (scene, solver) = small_scene(0.01);
    let p = jtcd(&scene);
    let first = 16;
    let (starts, v_before) = planned_state(&p, first);
    let leg = leg_of(&scene, &p, first, starts, v_before);
    let rest = &p.slots[first..];
    let m = metrics(&leg, p.solver.objective_over, rest);
    assert!((m.maee / p.metrics.maee - 1.0).abs() < 1e-9, "{} against {}", m.maee, p.metrics.maee);
    assert!((m.apc_w / p.metrics.apc_w - 1.0).abs() < 1e-9, "{} against {}", m.apc_w, p.metrics.apc_w);
    assert!(verify::check_slots(&leg, &solver, rest).passed);
    let re = planner::replan(&leg, &p.solver, p.scheme, rest, &mut []).unwrap();
    assert_eq!(re.history[0].maee, m.maee, "the re-plan's start is the plan in force");
    assert!(verify::verify(&leg, &re).passed);
    let gain = re.metrics.maee / p.metrics.maee - 1.0;
    assert!((0.0..0.01).contains(&gain), "{} against {}", re.metrics.maee, p.metrics.maee);
}

/// A re-plan from a state the plan did not expect (off its path, at another velocity) starts
/// exactly there, accelerates from that velocity within the plan's a_max, and ends where the
/// mission ends.
#[test]
fn issue_36_a_replan_respects_the_state_it_starts_from() {
    let (scene, _) = small_scene(0.01);
    let p = jtcd(&scene);
    let first = 12;
    let (starts, v_before) = planned_state(&p, first);
    // Off the path by half a metre, the UAVs further apart (C3 holds at the pinned start).
    let apart = (starts[1] - starts[0]).normalize() * 0.5;
    let starts = [starts[0] - apart, starts[1] + apart];
    let v_before = [v_before[0] + Vector3::new(0.2, 0.1, 0.0), v_before[1] + Vector3::new(-0.1, 0.2, 0.0)];
    let leg = leg_of(&scene, &p, first, starts, v_before);
    let re = planner::replan(&leg, &p.solver, p.scheme, &p.slots[first..], &mut []).unwrap();
    assert!(verify::verify(&leg, &re).passed, "{}", verify::verify(&leg, &re).to_text());
    assert_eq!(re.slots.len(), scene.slots - first);
    let dv = scene.uirs.plan_a_max_mps2() * scene.slot_s * (1.0 + 1e-6);
    let (s0, last) = (&re.slots[0], re.slots.last().unwrap());
    for (i, (q0, v0, end, q_end)) in
        [(s0.q_r(), s0.v_r(), scene.uirs.start, last.q_r()), (s0.q_j(), s0.v_j(), scene.ucj.start, last.q_j())]
            .into_iter()
            .enumerate()
    {
        assert!((q0 - starts[i]).norm() < 1e-6, "{q0} against {}", starts[i]);
        assert!((v0 - v_before[i]).norm() <= dv, "{} m/s of change in one slot", (v0 - v_before[i]).norm());
        assert!((q_end - end).norm() < 1e-6);
    }
}

/// In still air the closed loop's junctions cost nothing: each re-plan's reference starts at
/// the UAV's own position and velocity, so the flight tracks to rounding through them.
#[test]
fn issue_36_closed_loop_in_still_air_tracks_through_every_replan() {
    let (scene, _) = small_scene(0.01);
    let p = jtcd(&scene);
    let replan = Some(Replanning { every_s: 2.0, tracking_m: 1.0 });
    let (report, _) = twin::simulate(&scene, &p, Options { trials: Some(100), replan, ..Options::default() }).unwrap();
    let c = report.closed_loop.as_ref().unwrap();
    assert_eq!(c.replans.len(), 4, "{:?}", c.replans);
    assert!(c.replans.iter().all(|r| r.why == Why::Period && r.refused.is_none()), "{:?}", c.replans);
    let s = &report.summary;
    assert!(s.max_tracking_error_m < 1e-6, "{}", s.max_tracking_error_m);
    assert!(s.violations.is_empty(), "{:?}", s.violations);
    assert_eq!(s.exact_covert_slot_fraction, 1.0);
    // Each re-plan counts the slots before it as flown: in still air the last one expects
    // what the twin then measures.
    let expected = c.maee_expected.unwrap();
    assert!((expected / s.maee_flown - 1.0).abs() < 0.01, "{expected} against {}", s.maee_flown);
    assert!(report.to_text().contains("closed loop: 4 re-plans flown, 0 refused"), "{}", report.to_text());
}

/// The small scene planned for still air, flown in gusts: open loop leaves its path; the
/// closed loop re-plans when a UAV strays and stays nearer, and is the same flight for the
/// same seed.
#[test]
fn issue_36_the_closed_loop_takes_back_the_path_and_is_deterministic() {
    let wind = "\n[simulation.wind]\nmean_mps = [0.0, 0.0, 0.0]\ngust_std_mps = 1.5\ngust_time_constant_s = 2.0\ndrag_per_s = 0.1\n";
    let still = "[mission]\ndesign_wind = { mean_mps = [0.0, 0.0, 0.0], gust_std_mps = 0.0, drag_per_s = 0.1 }\n";
    let text = small_scene_text(0.01).replace("[mission]\n", still) + wind;
    let (scene, solver) = Scene::from_toml_str(&text, Path::new("gusts.toml")).unwrap();
    let p = planner::plan(&scene, &solver, Scheme::Jtcd, &mut []).unwrap();
    let options = Options { trials: Some(100), ..Options::default() };
    let (open, _) = twin::simulate(&scene, &p, Options { open_loop: true, ..options }).unwrap();
    assert!(open.closed_loop.is_none());
    let replan = Some(Replanning { every_s: 5.0, tracking_m: 0.5 });
    let closed = Options { replan, ..options };
    let (report, _) = twin::simulate(&scene, &p, closed).unwrap();
    let c = report.closed_loop.as_ref().unwrap();
    assert!(c.replans.iter().any(|r| matches!(r.why, Why::Tracking { error_m } if error_m > 0.5)), "{:?}", c.replans);
    // Off by more than the plan's allowance, a re-plan starts where the UAVs are.
    assert!(c.replans.iter().filter(|r| matches!(r.why, Why::Tracking { .. })).all(|r| r.origin == Origin::Measured));
    assert!(
        report.summary.max_tracking_error_m < open.summary.max_tracking_error_m,
        "closed {} against open {}",
        report.summary.max_tracking_error_m,
        open.summary.max_tracking_error_m
    );
    let (again, _) = twin::simulate(&scene, &p, closed).unwrap();
    let strip = |r: &twin::Report| {
        let mut v = serde_json::to_value(r).unwrap();
        for x in v["closed_loop"]["replans"].as_array_mut().unwrap() {
            x["compute_s"] = 0.0.into();
        }
        v["closed_loop"]["max_compute_s"] = 0.0.into();
        v["closed_loop"]["mean_compute_s"] = 0.0.into();
        v
    };
    assert_eq!(strip(&report), strip(&again));
}

/// Issue 36: a twin's wind with gusts flies closed loop, every 3 s, unless the scene says
/// otherwise; `replan_every_s = 0` replays the plan, and a steady wind has nothing to re-plan for.
#[test]
fn issue_36_gusts_fly_closed_loop_by_default() {
    let wind = |gust: f64| {
        format!("\n[simulation.wind]\nmean_mps = [5.0, 0.0, 0.0]\ngust_std_mps = {gust:?}\ngust_time_constant_s = 2.0\ndrag_per_s = 0.1\n")
    };
    let loop_of = |gust: f64, every: Option<&str>| {
        let mut text = small_scene_text(0.01) + &wind(gust);
        if let Some(every) = every {
            text = text.replace("physics_substeps = 10 ", &format!("replan_every_s = {every}\nphysics_substeps = 10 "));
        }
        Scene::from_toml_str(&text, Path::new("gusts.toml")).unwrap().0.simulation.replanning()
    };
    let every = |every_s: f64| Some(Replanning { every_s, tracking_m: 1.0 });
    assert_eq!(loop_of(2.0, None), every(covert_twin::scene::DEFAULT_GUSTY_REPLAN_S));
    assert_eq!(loop_of(2.0, None), every(3.0));
    assert_eq!(loop_of(2.0, Some("0.0")), None);
    assert_eq!(loop_of(2.0, Some("5.0")), every(5.0));
    assert_eq!(loop_of(0.0, None), None);
    assert_eq!(loop_of(0.0, Some("2.0")), every(2.0));
    assert_eq!(small_scene(0.01).0.simulation.replanning(), None);
}
