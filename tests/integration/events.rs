//! Events in flight (issue 36, item 4): a Willie that appears and a UE that leaves, which the
//! plan was not made for. Open loop, the report names the slots they break; the closed loop
//! re-plans at the event for who is there.

use crate::common;

use std::path::Path;

use common::small_scene_text;
use covert_twin::plan::{Plan, Scheme};
use covert_twin::planner;
use covert_twin::scene::{Happening, Replanning};
use covert_twin::twin::closed_loop::Why;
use covert_twin::twin::{self, events, Listener, Options, Report, SlotFlag};
use covert_twin::{verify, Scene};

fn scene_with(extra: &str) -> (Scene, covert_twin::settings::SolverSettings) {
    Scene::from_toml_str(&(small_scene_text(0.01) + extra), Path::new("events.toml")).unwrap()
}

/// The small scene's plan, made without the events (an event changes no plan input).
fn plan_of(scene: &Scene, solver: &covert_twin::settings::SolverSettings) -> Plan {
    let mut quiet = scene.clone();
    quiet.events.clear();
    assert_eq!(quiet.fingerprint(), scene.fingerprint(), "events are not a plan input");
    planner::plan(&quiet, solver, Scheme::Jtcd, &mut []).unwrap()
}

/// Open loop, then closed loop re-planning at events only.
fn fly_both(scene: &Scene, p: &Plan) -> (Report, Report) {
    let options = Options { trials: Some(200), ..Options::default() };
    let (open, _) = twin::simulate(scene, p, options).unwrap();
    let replan = Some(Replanning { every_s: 1e3, tracking_m: 1e3 });
    let (closed, _) = twin::simulate(scene, p, Options { replan, ..options }).unwrap();
    (open, closed)
}

/// A Willie appears at 3 s 5 m from the UE the plan serves at 6 s, in that UE's beam. The
/// open loop's report names the slots it detects in (after the event, none before); the
/// closed loop re-plans at the event, from its first slot, and is covert toward it in every
/// slot after.
#[test]
fn issue_36_a_willie_appearing_breaks_the_open_loop_and_the_closed_loop_stays_covert() {
    let (quiet, solver) = scene_with("");
    let p = planner::plan(&quiet, &solver, Scheme::Jtcd, &mut []).unwrap();
    let n = (quiet.slots * 6 / 10..quiet.slots).find(|&n| p.slots[n].p_a > 0.0).unwrap();
    let q = quiet.ues[p.slots[n].ue] + nalgebra::Vector3::new(5.0, 0.0, 0.0);
    let event = format!("\n[[events]]\nat_s = 3.0\nkind = \"willie_appears\"\nposition_m = [{}, {}]\n", q.x, q.y);
    let (scene, _) = scene_with(&event);
    let p = plan_of(&scene, &solver);
    let from = events::from_slot(&scene, 3.0);
    assert_eq!(from, 13, "the first slot whose window [t_n − δt/2, t_n + δt/2] begins at 3 s or after");
    let warden = Listener::Warden { warden: 0 };
    let (open, closed) = fly_both(&scene, &p);

    let e = &open.events[0];
    assert_eq!((e.from_slot, e.listener), (from, warden));
    assert!(!e.broken_slots.is_empty(), "the plan was not made for this Willie: {:?}", open.summary);
    assert!(e.broken_slots.iter().all(|&b| b >= from));
    for &b in &e.broken_slots {
        let flags = &open.slots[b].flags;
        assert!(
            flags.contains(&SlotFlag::ZetaShort { willie: warden })
                || flags.contains(&SlotFlag::NotCovert { willie: warden })
        );
    }
    // Before the event it is not there: absent, and no Willie of those slots.
    let m = scene.listener_count();
    for r in &open.slots[..from] {
        assert_eq!(r.absent, vec![m]);
        assert!(r.willies.iter().all(|w| w.ue != m));
    }
    assert!(open.to_text().contains("a Willie appears at"), "{}", open.to_text());
    assert!(open.to_text().contains("NOT covert toward it in"), "{}", open.to_text());

    let c = closed.closed_loop.as_ref().unwrap();
    let at_event: Vec<_> = c.replans.iter().filter(|r| r.why == Why::Event { index: 0 }).collect();
    assert_eq!(at_event.len(), 1, "{:?}", c.replans);
    assert_eq!(at_event[0].first_slot, from);
    assert!(at_event[0].refused.is_none(), "{:?}", at_event[0].refused);
    assert!(closed.events[0].broken_slots.is_empty(), "{:?}", closed.events[0]);
    for r in &closed.slots[from..] {
        let w = r.willies.iter().find(|w| w.ue == m).expect("the warden is a Willie of every slot after");
        assert!(w.zeta_exact >= 1.0 - scene.epsilon, "slot {}: ζ* {}", r.slot, w.zeta_exact);
    }
    assert_eq!(closed.summary.exact_covert_slot_fraction, 1.0);
    assert!(closed.summary.violations.is_empty());
}

/// UE 3 leaves at 4 s. Open loop, the slots the plan gives it after carry nothing and are
/// named; the closed loop gives them to the others, and the flown mAEE is over those who stay.
#[test]
fn issue_36_a_ue_leaving_is_served_no_more_and_listens_no_more() {
    let (scene, solver) = scene_with("\n[[events]]\nat_s = 4.0\nkind = \"ue_leaves\"\nue = 3\n");
    let p = plan_of(&scene, &solver);
    let from = events::from_slot(&scene, 4.0);
    let (open, closed) = fly_both(&scene, &p);
    let planned_to_it: Vec<usize> =
        (from..scene.slots).filter(|&n| p.slots[n].ue == 3 && p.slots[n].p_a > 0.0).collect();
    assert!(!planned_to_it.is_empty(), "the plan serves UE 3 after 4 s");
    assert_eq!(open.events[0].broken_slots, planned_to_it);
    for r in &open.slots[from..] {
        assert!(r.absent.contains(&3) && r.willies.iter().all(|w| w.ue != 3));
        if r.ue == 3 {
            assert_eq!(r.rate_flown_bps, 0.0);
        }
    }
    let c = closed.closed_loop.as_ref().unwrap();
    assert!(c.replans.iter().any(|r| r.why == Why::Event { index: 0 } && r.refused.is_none()), "{:?}", c.replans);
    assert!(closed.events[0].broken_slots.is_empty(), "{:?}", closed.events[0]);
    // The flown mAEE is the least of those who stay.
    for report in [&open, &closed] {
        let mut aee = [0.0; 5];
        for r in &report.slots {
            aee[r.ue] += r.rate_flown_bps / r.power_flown_w / scene.slots as f64;
        }
        let staying = [0, 1, 2, 4].map(|k| aee[k]).into_iter().fold(f64::INFINITY, f64::min);
        assert!(
            (report.summary.maee_flown / staying - 1.0).abs() < 1e-9,
            "{} against {staying}",
            report.summary.maee_flown
        );
    }
    assert_eq!(closed.summary.exact_covert_slot_fraction, 1.0);
    assert!(matches!(scene.events[0].what, Happening::UeLeaves { ue: 3 }));
}

/// A scene's warden listens in every slot: the plan is covert toward it as toward any Willie
/// (verify recomputes it), and the twin judges it in every slot.
#[test]
fn issue_36_a_scene_warden_is_a_willie_of_every_slot() {
    let (scene, solver) = scene_with("\n[wardens]\npositions_m = [[0.0, -60.0]]\n");
    let p = planner::plan(&scene, &solver, Scheme::Jtcd, &mut []).unwrap();
    assert!(verify::verify(&scene, &p).passed);
    let (report, _) = twin::simulate(&scene, &p, Options { trials: Some(200), ..Options::default() }).unwrap();
    let m = scene.ues.len();
    for r in &report.slots {
        let w = r.willies.iter().find(|w| w.ue == m).expect("the warden listens in every slot");
        assert!(w.zeta_exact >= 1.0 - scene.epsilon, "slot {}: ζ* {}", r.slot, w.zeta_exact);
    }
    // Moved onto the plan's own path, the plan made without it is refused by verify.
    let (quiet, _) = scene_with("");
    let q = p.slots[quiet.slots / 2].q_r();
    let (near, _) = scene_with(&format!("\n[wardens]\npositions_m = [[{}, {}]]\n", q.x, q.y));
    let mut stamped = planner::plan(&quiet, &solver, Scheme::Jtcd, &mut []).unwrap();
    stamped.scene_fingerprint = near.fingerprint();
    stamped.scene_inputs = near.plan_inputs();
    assert!(!verify::verify(&near, &stamped).passed, "a plan made without the warden is not covert toward it");
}
