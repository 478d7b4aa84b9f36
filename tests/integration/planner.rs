//! The planner on small scenes: every block's proposal is feasible and does not lower the
//! true mAEE, the schemes are ordered, the verifier catches planted violations, and plans
//! round-trip through JSON.

use crate::common;

use std::path::Path;

use common::small_scene;
use covert_twin::links::SlotGains;
use covert_twin::plan::{metrics, Plan, Scheme, Slot};
use covert_twin::planner;
use covert_twin::planner::blocks::{power, schedule, trajectory};
use covert_twin::planner::starts::circles;
use covert_twin::scene::Craft;
use covert_twin::settings::SolverSettings;
use covert_twin::verify;
use covert_twin::Scene;

fn assert_feasible(scene: &Scene, solver: &SolverSettings, slots: &[Slot], what: &str) {
    let v = verify::check_slots(scene, solver, slots);
    let failure = v.failures().next();
    if let Some(c) = failure {
        panic!("{what}: {} violated by {:.3e} at slot {:?}", c.name, c.worst_relative, c.slot);
    }
}

#[test]
fn initial_point_is_feasible_and_serves_every_ue() {
    let (scene, solver) = small_scene(0.01);
    let slots = circles::initial_slots(&scene, &solver).unwrap();
    assert_feasible(&scene, &solver, &slots, "IFTR");
    for k in 0..scene.ues.len() {
        assert!(slots.iter().any(|s| s.ue == k), "UE {k} has no slot");
    }
    assert!(metrics(&scene, solver.objective_over, &slots).maee > 0.0);
    // E2: per-slot initial powers sum within the budget.
    let total: f64 = slots.iter().map(|s| s.p_a + s.p_j_hat).sum();
    assert!(total <= scene.power.p_total_w * (1.0 + 1e-12));
}

#[test]
fn every_block_proposes_a_feasible_point_that_does_not_lower_the_objective() {
    let (scene, solver) = small_scene(0.01);
    let start = circles::initial_slots(&scene, &solver).unwrap();
    let base = metrics(&scene, solver.objective_over, &start).maee;
    let (sched, _) = schedule::optimise(&scene, &solver, &start).unwrap();
    assert_feasible(&scene, &solver, &sched, "P1");
    assert!(sched.iter().all(|s| s.ue < scene.ues.len()));
    assert!(metrics(&scene, solver.objective_over, &sched).maee >= base * (1.0 - 1e-9), "P1 lowered mAEE");
    let (pow, _) = power::optimise(&scene, &solver, &sched).unwrap();
    assert_feasible(&scene, &solver, &pow, "P2");
    let after_power = metrics(&scene, solver.objective_over, &pow).maee;
    assert!(after_power >= metrics(&scene, solver.objective_over, &sched).maee * (1.0 - 1e-9), "P2 lowered mAEE");
    // P2 exact form: p_a sits at the covert cap p_a = cap·p̂_j in every slot, less the slack.
    // (The cap of each slot's own path, as the planner judges it: covert over its mean.)
    for (n, s) in pow.iter().enumerate() {
        let cap = covert_twin::planner::covert_cap::judged_gains(&scene, &solver, &pow, n, &s.irs_phases)
            .covert_cap(&scene, s.ue);
        assert!(s.p_a <= cap * s.p_j_hat, "p_a above the cap");
        assert!(s.p_a >= cap * s.p_j_hat * (1.0 - 2.0 * solver.margins.covert_slack) - 1e-15, "p_a well below the cap");
    }
    for craft in [Craft::Ucj, Craft::Uirs] {
        let (moved, _) = trajectory::optimise(&scene, &solver, &start, craft).unwrap();
        assert_feasible(&scene, &solver, &moved, "trajectory");
        assert!(metrics(&scene, solver.objective_over, &moved).maee >= base, "{craft:?} lowered mAEE");
    }
}

#[test]
fn schemes_are_ordered_and_histories_never_decrease() {
    let (scene, solver) = small_scene(0.01);
    let mut maee = std::collections::HashMap::new();
    for scheme in [Scheme::Iftr, Scheme::Cd, Scheme::Td, Scheme::Jtcd] {
        let p = planner::plan(&scene, &solver, scheme, &mut []).unwrap();
        let v = verify::verify(&scene, &p);
        assert!(v.passed, "{scheme:?}: {:?}", v.failures().collect::<Vec<_>>());
        for w in p.history.windows(2) {
            assert!(w[1].maee >= w[0].maee, "{scheme:?}: history decreased");
        }
        maee.insert(scheme, p.metrics.maee);
    }
    assert!(maee[&Scheme::Jtcd] >= maee[&Scheme::Cd]);
    assert!(maee[&Scheme::Cd] >= maee[&Scheme::Iftr]);
    assert!(maee[&Scheme::Td] >= maee[&Scheme::Iftr]);
    assert!(maee[&Scheme::Cd] > maee[&Scheme::Iftr] * 1.5, "CD should improve on IFTR");
}

#[test]
fn plan_json_round_trips() {
    let (scene, solver) = small_scene(0.01);
    let p = planner::plan(&scene, &solver, Scheme::Cd, &mut []).unwrap();
    let text = serde_json::to_string(&p).unwrap();
    let back: Plan = serde_json::from_str(&text).unwrap();
    assert_eq!(p, back);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in ["scheme", "epsilon", "slots", "history", "metrics"] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    for key in ["ue", "p_a", "p_j_hat", "q_r", "v_r", "q_j", "v_j"] {
        assert!(v["slots"][0].get(key).is_some(), "slot lacks {key}");
    }
    assert_eq!(v["scheme"], "cd");
    assert!(v["history"][0].get("iteration").is_some() && v["history"][0].get("maee").is_some());
    for key in ["maee", "mact_bps", "apc_w"] {
        assert!(v["metrics"][key].is_number());
    }
}

#[test]
fn same_scene_gives_the_same_plan() {
    let (scene, solver) = small_scene(0.01);
    let a = planner::plan(&scene, &solver, Scheme::Jtcd, &mut []).unwrap();
    let b = planner::plan(&scene, &solver, Scheme::Jtcd, &mut []).unwrap();
    assert_eq!(a.slots, b.slots);
    assert_eq!(a.metrics, b.metrics);
}

/// One planted violation per constraint kind; the verifier must name it.
#[test]
fn verifier_catches_each_kind_of_violation() {
    let (scene, solver) = small_scene(0.01);
    let good = planner::plan(&scene, &solver, Scheme::Cd, &mut []).unwrap();
    assert!(verify::verify(&scene, &good).passed);
    let n = good.slots.len();
    type Plant = Box<dyn Fn(&mut Plan)>;
    let cases: Vec<(&str, Plant)> = vec![
        ("C1 UIRS start/end", Box::new(|p| p.slots[0].q_r[0] += 1.0)),
        ("C1 UIRS zone", Box::new(move |p| p.slots[n / 2].q_r = [250.0, 0.0, 50.0])),
        ("C1 UIRS dynamics", Box::new(move |p| p.slots[n / 2].v_r[1] += 2.0)),
        ("C1 UIRS speed", Box::new(move |p| p.slots[n - 1].v_r = [30.0, 0.0, 0.0])),
        ("C1 UIRS altitude", Box::new(move |p| p.slots[3].q_r[2] = 40.0)),
        ("C2 UCJ acceleration", Box::new(move |p| p.slots[n - 1].v_j[0] += 5.0)),
        ("C3 safety distance", Box::new(move |p| p.slots[5].q_j = p.slots[5].q_r)),
        ("C4/E7 one UE per slot", Box::new(|p| p.slots[2].ue = 99)),
        ("C5 IRS phases", Box::new(|p| p.slots[1].irs_phases.pop().map(|_| ()).unwrap_or(()))),
        ("C6 p_a range", Box::new(|p| p.slots[4].p_a = 2.0)),
        ("C6 p̂_j range", Box::new(|p| p.slots[4].p_j_hat = -0.1)),
        ("C6 total power", Box::new(|p| p.slots.iter_mut().for_each(|s| s.p_j_hat = 0.9))),
        // In every slot: a slot whose Willies sit in the array's nulls may take 50× alone.
        ("C7 covertness (exact array)", Box::new(|p| p.slots.iter_mut().for_each(|s| s.p_a *= 50.0))),
        // The plan keeps a margin for the slot's motion: a few per cent over it breaks C7~.
        ("C7~ covertness (L² bound)", Box::new(|p| p.slots[6].p_a *= 1.5)),
        ("objective mAEE", Box::new(|p| p.metrics.maee *= 1.1)),
    ];
    for (name, plant) in cases {
        let mut bad = good.clone();
        plant(&mut bad);
        let v = verify::verify(&scene, &bad);
        assert!(!v.passed, "{name}: not caught");
        assert!(
            v.failures().any(|c| c.name == name),
            "{name}: reported {:?}",
            v.failures().map(|c| c.name).collect::<Vec<_>>()
        );
    }
}

/// A scene whose paper-style initial point would starve UEs: at ε = 0.0005 the initial ratio
/// p_a/p̂_j = 1/2 hides no UE from every Willie, so the uniform draw among covert UEs finds
/// none; the initial point lowers p_a instead and every UE still gets slots.
#[test]
fn starving_initial_point_still_gives_a_positive_verified_plan() {
    let (scene, solver) = small_scene(0.0005);
    let (q_r, _) = circles::circle(&scene, &scene.uirs);
    let (q_j, _) = circles::circle(&scene, &scene.ucj);
    let ratio = 0.5;
    let starved: Vec<usize> = (0..scene.ues.len())
        .filter(|&k| {
            (0..scene.slots).all(|n| {
                SlotGains::aligned(&scene, &q_r[n], &q_j[n], k, covert_twin::links::Judging::planned(&scene, &solver))
                    .covert_cap(&scene, k)
                    < ratio
            })
        })
        .collect();
    assert!(!starved.is_empty(), "the scene should starve some UE at the paper's initial powers");
    for scheme in [Scheme::Iftr, Scheme::Jtcd] {
        let p = planner::plan(&scene, &solver, scheme, &mut []).unwrap();
        assert!(p.metrics.maee > 0.0, "{scheme:?}: mAEE = 0");
        assert!(verify::verify(&scene, &p).passed, "{scheme:?} fails verify");
    }
}

/// Once a clear error ("the initial circles … break C1 UIRS speed"); now the initial point
/// flies the largest lap the limits allow, so a scene with a feasible plan always plans.
#[test]
fn unflyable_initial_circle_flies_a_smaller_lap() {
    // One lap of the paper's 100 m circle in 1 s would need 700 m/s.
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/paper.toml")).unwrap();
    let text = text.replace("duration_s = 30.0", "duration_s = 1.0");
    let (scene, solver) = Scene::from_toml_str(&text, Path::new("fast.toml")).unwrap();
    let (label, slots) = circles::initial_point(&scene, &solver).unwrap();
    assert_feasible(&scene, &solver, &slots, &label);
    let p = planner::plan(&scene, &solver, Scheme::Jtcd, &mut []).unwrap();
    assert!(verify::verify(&scene, &p).passed);
}

#[test]
fn paper_power_form_reaches_the_exact_forms_point() {
    let (scene, mut solver) = small_scene(0.01);
    let start = circles::initial_slots(&scene, &solver).unwrap();
    let (exact, one) = power::optimise(&scene, &solver, &start).unwrap();
    solver.power_form = power::PowerForm::Paper;
    let (paper, many) = power::optimise(&scene, &solver, &start).unwrap();
    assert_feasible(&scene, &solver, &paper, "P2.2");
    let (e, p) =
        (metrics(&scene, solver.objective_over, &exact).maee, metrics(&scene, solver.objective_over, &paper).maee);
    assert!(p >= metrics(&scene, solver.objective_over, &start).maee);
    assert!((p - e).abs() <= 1e-3 * e, "paper form {p} vs exact {e}");
    assert_eq!(one.solves, 1);
    assert!(many.solves > 1, "the SCA should need several steps");
}

/// Regression (issue 11): a plausible scene with `noise_dbm = 0` ended in "clarabel ended with status
/// InsufficientProgress"; the link budget is now judged in the user's terms first.
#[test]
fn issue_11_hopeless_link_budget_is_refused_in_the_users_terms() {
    let text = common::small_scene_text(0.01).replace("noise_dbm = -180.0", "noise_dbm = 0.0");
    let (scene, solver) = Scene::from_toml_str(&text, Path::new("loud.toml")).unwrap();
    let err = planner::plan(&scene, &solver, Scheme::Cd, &mut []).unwrap_err().to_string();
    assert!(err.contains("link budget") && err.contains("radio.noise_dbm = 0 dBm") && err.contains("dB"), "{err}");
    assert!(!err.contains("clarabel"), "{err}");
    // A noisy but workable scene still plans.
    let text = common::small_scene_text(0.01).replace("noise_dbm = -180.0", "noise_dbm = -90.0");
    let (scene, solver) = Scene::from_toml_str(&text, Path::new("noisy.toml")).unwrap();
    let p = planner::plan(&scene, &solver, Scheme::Cd, &mut []).unwrap();
    assert!(verify::verify(&scene, &p).passed);
}

/// The exact leakage: the plan verifies under C7 with the exact array factor (the L² bound is
/// no longer required of it), beats the bound's plan, and the twin finds it covert.
#[test]
fn exact_covertness_plans_verify_beat_the_bound_and_fly_covert() {
    use covert_twin::settings::Covertness;
    let (bound_scene, bound_solver) = small_scene(0.01);
    let exact_solver = SolverSettings { covertness: Covertness::Exact, ..bound_solver };
    let bound = planner::plan(&bound_scene, &bound_solver, Scheme::Cd, &mut []).unwrap();
    let exact = planner::plan(&bound_scene, &exact_solver, Scheme::Cd, &mut []).unwrap();
    assert_eq!(exact.solver.covertness, Covertness::Exact);
    // verify takes the covertness the plan claims, whatever the scene's [solver] says.
    let v = verify::verify(&bound_scene, &exact);
    assert!(v.passed, "{:?}", v.failures().collect::<Vec<_>>());
    let c7 = |name: &str| v.checks.iter().find(|c| c.name == name).unwrap().clone();
    assert!(c7("C7 covertness (exact array)").required);
    // Where p_a is held by its range or the budget rather than by the bound (the small
    // scene's plans since issue 18's step tolerance), the exact plan need not exceed the bound.
    assert!(!c7("C7~ covertness (L² bound)").required);
    // Covert over the slot, the exact leakage gains little here: the small scene's UAVs move
    // up to v_max·δt/2 in a slot, which blurs every null (docs/notes/2026-12-25-results-notebook.md).
    assert!(exact.metrics.maee > bound.metrics.maee, "exact {} vs bound {}", exact.metrics.maee, bound.metrics.maee);
    let (report, _) = covert_twin::twin::simulate(
        &bound_scene,
        &exact,
        covert_twin::twin::Options { trials: Some(2000), ..Default::default() },
    )
    .unwrap();
    assert!(report.plan_violations.is_empty());
    assert!(report.summary.covert_slot_fraction >= 0.99, "{}", report.summary.covert_slot_fraction);
    // The analytic verdict at the flown positions: the summary and the slot flags agree.
    let eps = bound_scene.epsilon;
    let short = report
        .slots
        .iter()
        .filter(|r| r.flags.iter().any(|f| matches!(f, covert_twin::twin::SlotFlag::ZetaShort { .. })))
        .count();
    assert_eq!(report.summary.exact_covert_slot_fraction, 1.0 - short as f64 / report.slots.len() as f64);
    let least = report.slots.iter().flat_map(|r| &r.willies).map(|w| w.zeta_exact).fold(1.0, f64::min);
    assert_eq!(report.summary.min_zeta_exact, least);
    assert_eq!(short > 0, least < 1.0 - eps);
}

/// An exact-covertness plan whose p_a sits 1 % above its exact covert cap in one slot is
/// rejected by verify (and the same plan claimed under the bound fails C7~ as well).
#[test]
fn exact_covertness_plan_one_percent_over_its_cap_in_one_slot_is_rejected() {
    use covert_twin::settings::Covertness;
    let (scene, mut solver) = small_scene(0.01);
    solver.covertness = Covertness::Exact;
    let mut p = planner::plan(&scene, &solver, Scheme::Cd, &mut []).unwrap();
    assert!(verify::verify(&scene, &p).passed);
    // The waypoint's exact cap (the plan's own judging), in a slot where 1 % over it stays
    // within p_a^max.
    let cap_of = |s: &covert_twin::plan::Slot| {
        SlotGains::with_phases(&scene, &s.q_r(), &s.q_j(), &s.irs_phases, covert_twin::links::Judging::of(&p.solver))
            .covert_cap(&scene, s.ue)
    };
    let n = (1..p.slots.len())
        .find(|&n| 1.01 * cap_of(&p.slots[n]) * p.slots[n].p_j_hat <= scene.power.p_a_max_w)
        .expect("a slot whose exact cap is below p_a^max");
    let s = &p.slots[n];
    let cap = cap_of(s);
    let (p_a, p_j) = (s.p_a, s.p_j_hat);
    p.slots[n].p_a = 1.01 * cap * p_j;
    assert!(p.slots[n].p_a > p_a);
    p.metrics = p.evaluate(&scene);
    let v = verify::verify(&scene, &p);
    assert!(!v.passed);
    let failed: Vec<&str> = v.failures().map(|c| c.name).collect();
    assert!(failed.contains(&"C7 covertness (exact array)"), "{failed:?}");
    assert_eq!(v.checks.iter().find(|c| c.name == "C7 covertness (exact array)").unwrap().slot, Some(n));
    // p_a above p_a_max would fail C6 too: the cap here is below it, so C7 alone fails.
    assert!(p.slots[n].p_a <= scene.power.p_a_max_w, "{} W", p.slots[n].p_a);
}

/// Issue 21.5: a power budget of 10⁻⁹ W, inside the documented range, plans with the
/// defaults (the budget row is scaled for clarabel), and the paper-form power block, which
/// cannot solve at that scale, says so in the user's terms.
#[test]
fn issue_21_tiny_power_budget_plans_or_is_refused_in_the_users_terms() {
    let text = common::small_scene_text(0.01).replace("p_total_w = 5.0", "p_total_w = 1e-9");
    let (scene, mut solver) = Scene::from_toml_str(&text, Path::new("tiny.toml")).unwrap();
    assert_eq!(scene.power.p_total_w, 1e-9);
    solver.starts = 1;
    let p = planner::plan(&scene, &solver, Scheme::Cd, &mut []).unwrap();
    assert!(verify::verify(&scene, &p).passed);
    assert!(p.metrics.maee > 0.0);
    assert!(p.slots.iter().map(|s| s.p_a + s.p_j_hat).sum::<f64>() <= 1e-9 * (1.0 + 1e-6));
    solver.power_form = covert_twin::settings::PowerForm::Paper;
    if let Err(e) = planner::plan(&scene, &solver, Scheme::Cd, &mut []) {
        let e = e.to_string();
        assert!(e.contains("power.p_total_w") && e.contains("power_form = \"exact\""), "{e}");
    }
}

/// Issue 35: every Bob's serving cap at once (one set of gains under the L² bound) is each
/// Bob's own, exactly, in the open and among buildings, under the bound and the exact leakage,
/// with and without a position margin; so is every Bob's cap from a Willie's least two.
#[test]
fn issue_35_every_bobs_cap_at_once_is_each_bobs_own() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(35);
    for path in ["scenes/paper.toml", "scenes/urban.toml", "tests/fixtures/cities/halls.toml"] {
        let (scene, base) = Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
        for (covertness, margin) in [("bound", 0.0), ("bound", 2.0), ("exact", 0.0), ("exact", 2.0)] {
            let mut solver = base;
            solver.covertness = if covertness == "bound" {
                covert_twin::settings::Covertness::Bound
            } else {
                covert_twin::settings::Covertness::Exact
            };
            solver.position_margin_m = margin;
            for _ in 0..20 {
                let at = |rng: &mut rand_chacha::ChaCha8Rng, z: f64| {
                    nalgebra::Vector3::new(rng.random_range(-150.0..150.0), rng.random_range(-150.0..150.0), z)
                };
                let (q_r, q_j) = (at(&mut rng, scene.uirs.start.z), at(&mut rng, scene.ucj.start.z));
                let all = circles::serving_caps(&scene, &solver, &q_r, &q_j);
                for (b, cap) in all.iter().enumerate() {
                    assert_eq!(
                        *cap,
                        circles::serving_cap(&scene, &solver, &q_r, &q_j, b),
                        "{path} {covertness} {margin}: UE {b}"
                    );
                }
                let cascaded: Vec<f64> = (0..scene.ues.len())
                    .map(|_| if rng.random_bool(0.3) { 0.0 } else { rng.random_range(0.0..1e-12) })
                    .collect();
                let jam: Vec<f64> = (0..scene.ues.len())
                    .map(|_| if rng.random_bool(0.3) { 0.0 } else { rng.random_range(0.0..1e-9) })
                    .collect();
                let caps = covert_twin::links::Caps::of(&scene, &cascaded, &jam);
                for b in 0..scene.ues.len() {
                    assert_eq!(caps.of_bob(b), covert_twin::links::covert_cap(&scene, b, &cascaded, &jam));
                }
            }
        }
    }
}

/// Issue 35: the scheduling blocks judged each (slot, UE) from a set of gains of its own,
/// O(N·K²·L), 26 s a block at 200 UEs. Every UE's cap and link from one set of gains is
/// each UE's own, exactly, in the open and among buildings, under the bound and the exact
/// leakage, with and without a margin, for the slot's own Bob and the others.
#[test]
fn issue_35_every_ues_schedule_gains_are_each_ues_own() {
    use covert_twin::planner::covert_cap::{gains_toward, toward_every_ue};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(36);
    for path in ["scenes/paper.toml", "scenes/urban.toml", "tests/fixtures/cities/halls.toml"] {
        let (scene, base) = Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
        let slots = circles::initial_slots(&scene, &base).unwrap();
        for (covertness, margin) in [
            (covert_twin::settings::Covertness::Bound, 0.0),
            (covert_twin::settings::Covertness::Bound, 2.0),
            (covert_twin::settings::Covertness::Exact, 1.0),
        ] {
            let solver = covert_twin::settings::SolverSettings { covertness, position_margin_m: margin, ..base };
            for _ in 0..10 {
                let n = rng.random_range(0..slots.len());
                let s = &slots[n];
                for (b, t) in toward_every_ue(&scene, &solver, &slots, n).iter().enumerate() {
                    let mut g = gains_toward(&scene, &solver, &slots, n, b);
                    // His gain as the objective counts his rate over the slot.
                    let phases = if b == s.ue {
                        s.irs_phases.clone()
                    } else {
                        let lambda = scene.radio.propagation.wavelength_m;
                        scene.irs.aligned_phases(&scene.ap, &s.q_r(), &scene.ues[b], lambda)
                    };
                    g.array[b] *= covert_twin::planner::drift::factor(&scene, &solver, &slots, n, b, &phases);
                    let own = (g.covert_cap(&scene, b), g.cascaded[b], g.array[b], g.jam[b]);
                    assert_eq!(
                        (t.cap, t.cascaded, t.array, t.jam),
                        own,
                        "{path} {covertness:?} {margin}: UE {b} (Bob {})",
                        s.ue
                    );
                    assert_eq!(t.bob(&scene, s.p_a, s.p_j_hat), g.bob(&scene, b, s.p_a, s.p_j_hat));
                }
            }
        }
    }
}

/// Issue 35: a scene with thousands of buildings outside the zone spent minutes on line of
/// sight and shadows that can never matter. The planner now plans without them: the plan is
/// the one of the scene without them, slot for slot, stamped with the whole scene's
/// fingerprint, and it verifies on the whole scene. A building near the zone is kept.
#[test]
fn issue_35_buildings_that_cannot_touch_the_mission_are_planned_without() {
    use rand::{Rng, SeedableRng};
    let (open, solver) = small_scene(0.01);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(35);
    let mut far = open.clone();
    let outside = open.zone_radius_m + 80.0;
    for _ in 0..2000 {
        let (r, a) = (rng.random_range(outside..10.0 * outside), rng.random_range(0.0..std::f64::consts::TAU));
        let (x, y) = (open.ap.x + r * a.cos(), open.ap.y + r * a.sin());
        far.buildings.push(covert_twin::scene::Building { min_m: [x, y, 0.0], max_m: [x + 5.0, y + 5.0, 200.0] });
    }
    assert!(far.buildings_near_zone(10.0).is_empty());
    assert_ne!(far.fingerprint(), open.fingerprint());
    let a = planner::plan(&open, &solver, Scheme::Jtcd, &mut []).unwrap();
    let b = planner::plan(&far, &solver, Scheme::Jtcd, &mut []).unwrap();
    assert_eq!(a.slots, b.slots);
    assert_eq!(b.scene_fingerprint, far.fingerprint());
    assert!(verify::verify(&far, &b).passed);
    // A building just outside the zone still counts.
    let mut near = open.clone();
    let edge = open.zone_radius_m + 1.0;
    near.buildings.push(covert_twin::scene::Building {
        min_m: [open.ap.x + edge, open.ap.y, 0.0],
        max_m: [open.ap.x + edge + 5.0, open.ap.y + 5.0, 200.0],
    });
    assert_eq!(near.buildings_near_zone(10.0), vec![0]);
}

/// Issue 33: the small scene planned first on a grid of 20 slots (`coarse_slots = 20`): the
/// plan is the mission's (its 40 slots, its fingerprint), verifies, records the grid it came
/// through, and is the same plan again.
#[test]
fn issue_33_coarse_to_fine_plans_the_missions_grid_and_records_the_coarser_one() {
    let (scene, solver) = small_scene(0.01);
    let solver = SolverSettings { coarse_slots: 20, ..solver };
    let p = planner::plan(&scene, &solver, Scheme::Jtcd, &mut []).unwrap();
    assert_eq!(p.slots.len(), scene.slots);
    assert_eq!(p.scene_fingerprint, scene.fingerprint());
    assert!(verify::verify(&scene, &p).passed);
    assert_eq!(p.coarse.len(), 1, "{:?}", p.coarse);
    let level = &p.coarse[0];
    assert_eq!((level.slots, level.lift_error.as_deref()), (20, None));
    assert!(level.maee > 0.0 && level.outer_iterations > 0);
    assert_eq!(p.starts.len(), 1);
    assert_eq!(p.starts[0].label, "the coarser grid's plan");
    // The polish starts from the lifted plan and keeps only what gains.
    assert!(p.metrics.maee >= p.starts[0].initial_maee.unwrap() * (1.0 - 1e-9));
    assert!(p.coarse_text().contains("first on 20 slots"), "{}", p.coarse_text());
    let again = planner::plan(&scene, &solver, Scheme::Jtcd, &mut []).unwrap();
    assert_eq!(serde_json::to_string(&p.slots).unwrap(), serde_json::to_string(&again.slots).unwrap());
    let direct = planner::plan(&scene, &SolverSettings { coarse_slots: 0, ..solver }, Scheme::Jtcd, &mut []).unwrap();
    assert!(direct.coarse.is_empty() && direct.coarse_text().is_empty());
}
