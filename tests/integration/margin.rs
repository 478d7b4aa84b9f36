//! The position margin of covertness: its worst-case gains bound every displacement within the
//! margin (by Monte Carlo and by an adversarial search), and plans made covert over the slot
//! (the planner's margin holds the slot's reach) stay covert over each slot's motion, which
//! plans made at the waypoints do not (issue 17).

use crate::common;

use common::{root, small_scene};
use covert_twin::links::{Judging, SlotGains, Worst};
use covert_twin::plan::{Plan, Scheme, Slot};
use covert_twin::planner;
use covert_twin::settings::{CovertOver, Covertness, SolverSettings};
use covert_twin::twin::{self, Options};
use covert_twin::verify;
use covert_twin::Scene;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};

fn in_ball(rng: &mut impl Rng, r: f64) -> Vector3<f64> {
    loop {
        let v = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        if v.norm() <= 1.0 {
            return v * r;
        }
    }
}

/// Random UAV positions and phases: aligned to a random Bob (every other UE then sits in a
/// sidelobe or a null, where the exact leakage is most sensitive) or random.
#[allow(clippy::type_complexity)]
fn cases(scene: &Scene, rng: &mut impl Rng, n: usize) -> Vec<(Vector3<f64>, Vector3<f64>, usize, Vec<f64>)> {
    let lambda = scene.radio.propagation.wavelength_m;
    (0..n)
        .map(|case| {
            let q_r = Vector3::new(rng.random_range(-150.0..150.0), rng.random_range(-150.0..150.0), 50.0);
            let q_j = Vector3::new(rng.random_range(-150.0..150.0), rng.random_range(-150.0..150.0), 50.0);
            let bob = case % scene.ues.len();
            let phases: Vec<f64> = if case % 2 == 0 {
                scene.irs.aligned_phases(&scene.ap, &q_r, &scene.ues[bob], lambda)
            } else {
                (0..scene.irs.elements()).map(|_| rng.random_range(0.0..std::f64::consts::TAU)).collect()
            };
            (q_r, q_j, bob, phases)
        })
        .collect()
}

/// Monte Carlo: at random UAV positions and phases, no displacement of both UAVs within r
/// gives a larger cascaded gain or array factor, or a smaller jamming gain, than [`Worst`];
/// and the bound is not vacuous: for a small r it stays within a few per cent of the nominal.
#[test]
fn worst_case_gains_bound_every_displacement_within_the_margin() {
    let (scene, _) = Scene::load(&root().join("scenes/paper.toml")).unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(21);
    for (q_r, q_j, _, phases) in cases(&scene, &mut rng, 40) {
        let nominal = SlotGains::with_phases(&scene, &q_r, &q_j, &phases, Judging::NOMINAL);
        for r in [0.001, 0.0075, 0.05, 0.5, 5.0] {
            let worst = Worst::new(&scene, &q_r, &q_j, &nominal.array, r);
            for _ in 0..200 {
                let moved = SlotGains::with_phases(
                    &scene,
                    &(q_r + in_ball(&mut rng, r)),
                    &(q_j + in_ball(&mut rng, r)),
                    &phases,
                    Judging::NOMINAL,
                );
                for k in 0..scene.ues.len() {
                    assert!(
                        moved.array[k] <= worst.array[k] * (1.0 + 1e-9) + 1e-12,
                        "r {r}: array {} > worst {}",
                        moved.array[k],
                        worst.array[k]
                    );
                    assert!(moved.cascaded[k] <= worst.cascaded[k] * (1.0 + 1e-12), "r {r}: cascaded");
                    assert!(moved.jam[k] >= worst.jam[k] * (1.0 - 1e-12), "r {r}: jam");
                }
            }
        }
        // Tight as r → 0: a millimetre moves the path gains by ~10⁻⁵ and the array factor's
        // root by a small fraction of L.
        let tiny = Worst::new(&scene, &q_r, &q_j, &nominal.array, 1e-3);
        let l = scene.irs.elements() as f64;
        for k in 0..scene.ues.len() {
            assert!(
                tiny.array[k].sqrt() - nominal.array[k].sqrt() <= 0.05 * l,
                "UE {k}: {} from {}",
                tiny.array[k],
                nominal.array[k]
            );
            assert!(tiny.cascaded[k] <= nominal.cascaded[k] * 1.001 && tiny.jam[k] >= nominal.jam[k] * 0.999);
        }
    }
}

/// Adversarial: a hill climb on the sphere |δ| = r (both UAVs, six coordinates) for the
/// largest leakage-to-jamming ratio |h̃|²A/g toward each UE, from the best of random starts;
/// it never passes [`Worst`]'s. And with the phases re-aligned toward Bob where the UIRS
/// lands, the array factor never passes [`Worst::realigned_array`].
#[test]
fn worst_case_survives_an_adversarial_search_on_the_sphere() {
    let (scene, _) = Scene::load(&root().join("scenes/paper.toml")).unwrap();
    let lambda = scene.radio.propagation.wavelength_m;
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    for (q_r, q_j, bob, phases) in cases(&scene, &mut rng, 12) {
        let nominal = SlotGains::with_phases(&scene, &q_r, &q_j, &phases, Judging::NOMINAL);
        for r in [0.0075, 0.5, 1.3] {
            let worst = Worst::new(&scene, &q_r, &q_j, &nominal.array, r);
            // The bound starts from the phases aligned toward Bob where the UIRS is.
            let aligned = SlotGains::aligned(&scene, &q_r, &q_j, bob, Judging::NOMINAL);
            let realigned = Worst::realigned_array(&scene, &q_r, bob, &aligned.array, r);
            for k in 0..scene.ues.len() {
                let on_sphere = |d: &[f64; 6]| {
                    let (a, b) = (Vector3::new(d[0], d[1], d[2]), Vector3::new(d[3], d[4], d[5]));
                    // Each UAV moves by up to r: scale the pair so that the larger move is r.
                    let s = r / a.norm().max(b.norm()).max(1e-300);
                    (q_r + a * s, q_j + b * s)
                };
                let ratio = |d: &[f64; 6]| {
                    let (r_, j_) = on_sphere(d);
                    let g = SlotGains::with_phases(&scene, &r_, &j_, &phases, Judging::NOMINAL);
                    (g.cascaded[k] * g.array[k] / g.jam[k], g.array[k])
                };
                let realigned_gain = |d: &[f64; 6]| {
                    let (r_, _) = on_sphere(d);
                    let p = scene.irs.aligned_phases(&scene.ap, &r_, &scene.ues[bob], lambda);
                    scene.irs.array_gain(&p, &scene.ap, &r_, &scene.ues[k], lambda)
                };
                let random =
                    |rng: &mut rand::rngs::StdRng| -> [f64; 6] { std::array::from_fn(|_| rng.random_range(-1.0..1.0)) };
                for (objective, bound) in [
                    (&ratio as &dyn Fn(&[f64; 6]) -> (f64, f64), worst.cascaded[k] * worst.array[k] / worst.jam[k]),
                    (&|d: &[f64; 6]| (realigned_gain(d), 0.0), realigned[k]),
                ] {
                    let mut best = (0..64)
                        .map(|_| random(&mut rng))
                        .max_by(|a, b| objective(a).0.total_cmp(&objective(b).0))
                        .unwrap();
                    let mut step = 0.5;
                    for _ in 0..300 {
                        let mut trial = best;
                        let i = rng.random_range(0..6);
                        trial[i] += rng.random_range(-step..step);
                        if objective(&trial).0 > objective(&best).0 {
                            best = trial;
                        } else {
                            step *= 0.99;
                        }
                    }
                    let found = objective(&best).0;
                    assert!(
                        found <= bound * (1.0 + 1e-9) + 1e-300,
                        "UE {k}, r {r}: the search found {found:e} above the bound {bound:e}"
                    );
                }
            }
        }
    }
}

/// Issue 17: an exact-leakage plan made at the waypoints only (`covert_over = "waypoint"`,
/// the method before format 3) verifies at its waypoints but leaks above the limit over its
/// slots, and the twin's slot-averaged verdict says so, naming the cause; claiming it was
/// made over the slots fails C7s. The default (over the slot) plan is covert over every
/// slot by an independent check at 11 positions per slot and in the twin, and still beats
/// the bound.
#[test]
fn issue_17_exact_plans_are_covert_over_the_whole_slot() {
    let (scene, mut solver) = small_scene(0.01);
    solver.covertness = Covertness::Exact;
    let options = Options { trials: Some(300), ..Default::default() };

    let at_waypoints = SolverSettings { covert_over: CovertOver::Waypoint, ..solver };
    let old = planner::plan(&scene, &at_waypoints, Scheme::Cd, &mut []).unwrap();
    let v = verify::verify(&scene, &old);
    assert!(v.passed, "{:?}", v.failures().collect::<Vec<_>>());
    let c7s = v.checks.iter().find(|c| c.name == "C7s covertness (slot average)").unwrap();
    assert!(
        !c7s.required && c7s.worst_relative > 1e-3,
        "the waypoint plan leaks {} over its slots",
        c7s.worst_relative
    );
    let (report, _) = twin::simulate(&scene, &old, options).unwrap();
    assert!(report.summary.exact_covert_slot_fraction < 1.0);
    let text = report.to_text();
    assert!(text.contains("covert at its waypoints only"), "{text}");
    let mut claimed = old.clone();
    claimed.solver.covert_over = CovertOver::Slot;
    assert!(verify::verify(&scene, &claimed).failures().any(|c| c.name == "C7s covertness (slot average)"));

    let slot = planner::plan(&scene, &solver, Scheme::Cd, &mut []).unwrap();
    let v = verify::verify(&scene, &slot);
    assert!(
        v.passed && v.checks.iter().any(|c| c.name == "C7s covertness (slot average)" && c.required),
        "{:?}",
        v.failures().collect::<Vec<_>>()
    );
    assert!(worst_over_slots(&scene, &slot, 11) <= 1e-6);
    let (report, _) = twin::simulate(&scene, &slot, options).unwrap();
    assert_eq!(
        report.summary.exact_covert_slot_fraction, 1.0,
        "least slot-averaged ζ* flown {}",
        report.summary.min_zeta_exact
    );
    assert!(!report.to_text().contains("WARNING"), "{}", report.to_text());

    let bound_solver = SolverSettings { covertness: Covertness::Bound, ..solver };
    let bound = planner::plan(&scene, &bound_solver, Scheme::Cd, &mut []).unwrap();
    assert!(worst_over_slots(&scene, &bound, 11) <= 1e-6);
    assert!(slot.metrics.maee > bound.metrics.maee, "exact {} vs bound {}", slot.metrics.maee, bound.metrics.maee);
    assert!(slot.metrics.maee < old.metrics.maee, "the slot's motion costs the exact plan nothing?");
}

/// The largest relative shortfall of ζ* below 1 − ε over every slot and Willie, the plan's
/// phases held and both UAVs at `s` evenly spaced instants of the slot, on the half-segments
/// toward the neighbouring waypoints, the received powers averaged (written here from the
/// gains alone, apart from `verify`'s C7s).
fn worst_over_slots(scene: &Scene, plan: &Plan, s: usize) -> f64 {
    let dt = scene.slot_s;
    let mut worst: f64 = 0.0;
    for (n, slot) in plan.slots.iter().enumerate() {
        let (mut leak, mut jam) = (vec![0.0; scene.ues.len()], vec![0.0; scene.ues.len()]);
        for i in 0..s {
            let tau = dt * (i as f64 / (s - 1) as f64 - 0.5);
            let w = if i == 0 || i == s - 1 { 0.5 } else { 1.0 } / (s - 1) as f64;
            let (v_r, v_j) = match (tau < 0.0, n) {
                (true, 0) => (Vector3::zeros(), Vector3::zeros()),
                (true, _) => (plan.slots[n - 1].v_r(), plan.slots[n - 1].v_j()),
                _ => (slot.v_r(), slot.v_j()),
            };
            let g = SlotGains::with_phases(
                scene,
                &(slot.q_r() + v_r * tau),
                &(slot.q_j() + v_j * tau),
                &slot.irs_phases,
                Judging::NOMINAL,
            );
            for m in 0..scene.ues.len() {
                let a = match plan.solver.covertness {
                    Covertness::Exact => g.array[m],
                    Covertness::Bound => scene.irs.leakage_bound(),
                };
                leak[m] += w * g.cascaded[m] * a;
                jam[m] += w * g.jam[m];
            }
        }
        for m in (0..scene.ues.len()).filter(|&m| m != slot.ue) {
            let zeta = 1.0 - slot.p_a * leak[m] / (slot.p_j_hat * jam[m]);
            worst = worst.max((1.0 - scene.epsilon - zeta) / scene.epsilon);
        }
    }
    worst
}

/// Issue 34: the slot-mean bounds ([`Worst::over_slot`]) hold for every path a slot may take.
/// Random waypoints (some within metres of a UE, where the path losses curve most), velocities
/// v[n−1], v[n] within v_max and a_max·δt of each other, both the plan's path (half-segments
/// to the neighbouring midpoints) and the twin's ramp, each instant moved by a random
/// tracking error up to the allowance: the gains averaged at 101 instants never pass the
/// bounds, and the bounds are far tighter than the ball's.
#[test]
fn issue_34_slot_mean_bounds_hold_over_every_flyable_path() {
    let (scene, _) = Scene::load(&root().join("scenes/paper.toml")).unwrap();
    let solver = SolverSettings::default();
    assert_eq!(solver.covert_over, CovertOver::SlotMean, "the default");
    let judging = Judging::planned(&scene, &solver);
    let spread = judging.spread.expect("a slot-mean judging");
    let (h, a_max, v_max) = (scene.slot_s, scene.uirs.a_max_mps2, scene.uirs.v_max_mps);
    let allowance = covert_twin::scene::TRACKING_ALLOWANCE_M;
    let mut rng = rand::rngs::StdRng::seed_from_u64(34);
    let in_disc = |rng: &mut rand::rngs::StdRng, r: f64| {
        let v = in_ball(rng, r);
        Vector3::new(v.x, v.y, 0.0)
    };
    let (mut any_gain, mut path_gain, mut ball_gain) = (0.0, 0.0, 0.0);
    for case in 0..200 {
        let place = |rng: &mut rand::rngs::StdRng| {
            if case % 4 == 0 {
                // Within 2–12 m of a UE at the flight altitude.
                let ue = scene.ues[rng.random_range(0..scene.ues.len())];
                let d = in_disc(rng, 1.0).normalize() * rng.random_range(2.0..12.0);
                Vector3::new(ue.x + d.x, ue.y + d.y, 50.0)
            } else {
                Vector3::new(rng.random_range(-180.0..180.0), rng.random_range(-180.0..180.0), 50.0)
            }
        };
        let (q_r, q_j) = (place(&mut rng), place(&mut rng));
        let bob = case % scene.ues.len();
        let phases = scene.irs.aligned_phases(&scene.ap, &q_r, &scene.ues[bob], scene.radio.propagation.wavelength_m);
        let nominal = SlotGains::with_phases(&scene, &q_r, &q_j, &phases, Judging::NOMINAL);
        let ball = Worst::new(&scene, &q_r, &q_j, &nominal.array, judging.margin_m);
        let any_path = Worst::over_slot(&scene, &q_r, &q_j, &nominal.array, judging.margin_m, spread, None);
        // Velocities: v[n] within v_max, v[n−1] within a_max·δt of it and within v_max.
        let velocities = |rng: &mut rand::rngs::StdRng| loop {
            let v = in_disc(rng, v_max);
            let before = v + in_disc(rng, a_max * h);
            if before.norm() <= v_max {
                return (before, v);
            }
        };
        let ((r0, r1), (j0, j1)) = (velocities(&mut rng), velocities(&mut rng));
        // The bounds from this path's own pieces ([`plan::slot_pieces`]), slot 1 of two.
        let slot = |q_r: Vector3<f64>, v_r: Vector3<f64>, q_j: Vector3<f64>, v_j: Vector3<f64>| Slot {
            ue: bob,
            p_a: 0.0,
            p_j_hat: 0.0,
            q_r: q_r.into(),
            v_r: v_r.into(),
            q_j: q_j.into(),
            v_j: v_j.into(),
            irs_phases: phases.clone(),
        };
        let slots = [slot(q_r - r0 * h, r0, q_j - j0 * h, j0), slot(q_r, r1, q_j, j1)];
        let pieces = covert_twin::plan::slot_pieces([Vector3::zeros(); 2], &slots, 1, h);
        let on_path = Worst::over_slot(&scene, &q_r, &q_j, &nominal.array, judging.margin_m, spread, Some(&pieces));
        for ramp in [false, true] {
            let at = |q: &Vector3<f64>, v0: &Vector3<f64>, v1: &Vector3<f64>, tau: f64| {
                if ramp {
                    // The twin's reference: from the previous midpoint, v ramping from v0 to v1.
                    let s = tau + 0.5 * h;
                    q - v0 * (0.5 * h) + v0 * s + (v1 - v0) / h * (0.5 * s * s)
                } else if tau < 0.0 {
                    q + v0 * tau
                } else {
                    q + v1 * tau
                }
            };
            let err: Vec<(Vector3<f64>, Vector3<f64>)> =
                (0..101).map(|_| (in_ball(&mut rng, allowance), in_ball(&mut rng, allowance))).collect();
            let taus: Vec<f64> = (0..101).map(|i| h * (i as f64 / 100.0 - 0.5)).collect();
            let weights = covert_twin::links::trapezoid(&taus);
            let k = scene.ues.len();
            let (mut cascaded, mut leak, mut jam) = (vec![0.0; k], vec![0.0; k], vec![0.0; k]);
            for ((tau, w), (e_r, e_j)) in taus.iter().zip(&weights).zip(&err) {
                let g = SlotGains::with_phases(
                    &scene,
                    &(at(&q_r, &r0, &r1, *tau) + e_r),
                    &(at(&q_j, &j0, &j1, *tau) + e_j),
                    &phases,
                    Judging::NOMINAL,
                );
                for m in 0..k {
                    cascaded[m] += w * g.cascaded[m];
                    leak[m] += w * g.cascaded[m] * g.array[m];
                    jam[m] += w * g.jam[m];
                }
            }
            for (form, bound) in [("any path", &any_path), ("its path", &on_path)] {
                for m in 0..k {
                    let tol = 1.0 + 1e-9;
                    assert!(cascaded[m] <= bound.cascaded[m] * tol, "case {case} UE {m}, {form}: cascaded mean above");
                    assert!(
                        leak[m] <= bound.cascaded[m] * bound.array[m] * tol,
                        "case {case} UE {m}, {form}: exact leakage mean above its bound"
                    );
                    assert!(jam[m] * tol >= bound.jam[m], "case {case} UE {m}, {form}: jamming mean below its bound");
                    assert!(bound.cascaded[m] <= ball.cascaded[m] && bound.jam[m] >= ball.jam[m]);
                }
            }
        }
        for m in 0..scene.ues.len() {
            any_gain += (any_path.cascaded[m] / nominal.cascaded[m]).ln();
            path_gain += (on_path.cascaded[m] / nominal.cascaded[m]).ln();
            ball_gain += (ball.cascaded[m] / nominal.cascaded[m]).ln();
        }
    }
    // Second order against first: on average the mean's bounds cost a small fraction of the
    // ball's, and the path's own pieces less again.
    assert!(any_gain < 0.25 * ball_gain, "any-path bound excess {any_gain} against the ball's {ball_gain}");
    assert!(path_gain < any_gain, "the path's bound {path_gain} against any path's {any_gain}");
}

/// Issue 34: with the defaults (covert over the slot's mean) the small scene's plan (δt =
/// 0.25 s, the coarsest committed slot) is worth at least 97 % of the same planner's plan
/// covert at its waypoints only, and far more than the ball's; it verifies, is covert over
/// every slot by an independent check at 101 positions a slot, and flies covert in the twin.
#[test]
fn issue_34_slot_mean_plans_cost_little_and_stay_covert() {
    let (scene, solver) = small_scene(0.01);
    assert_eq!(solver.covert_over, CovertOver::SlotMean);
    let plan = |covert_over| planner::plan(&scene, &SolverSettings { covert_over, ..solver }, Scheme::Jtcd, &mut []);
    let (mean, ball, waypoint) =
        (plan(CovertOver::SlotMean).unwrap(), plan(CovertOver::Slot).unwrap(), plan(CovertOver::Waypoint).unwrap());
    let ratio = mean.metrics.maee / waypoint.metrics.maee;
    assert!(ratio >= 0.97, "slot mean {} against waypoint {}: {ratio}", mean.metrics.maee, waypoint.metrics.maee);
    assert!(
        mean.metrics.maee > ball.metrics.maee,
        "slot mean {} against ball {}",
        mean.metrics.maee,
        ball.metrics.maee
    );
    let v = verify::verify(&scene, &mean);
    assert!(v.passed, "{:?}", v.failures().collect::<Vec<_>>());
    assert!(worst_over_slots(&scene, &mean, 101) <= 1e-6);
    let (report, _) = twin::simulate(&scene, &mean, Options { trials: Some(300), ..Default::default() }).unwrap();
    assert_eq!(report.summary.exact_covert_slot_fraction, 1.0, "least flown ζ* {}", report.summary.min_zeta_exact);
}
