//! The position margin of covertness: its worst-case gains bound every displacement within the
//! margin (by Monte Carlo and by an adversarial search), and plans made covert over the slot
//! (the planner's margin holds the slot's reach) stay covert over each slot's motion, which
//! plans made at the waypoints do not (issue 17).

mod common;

use common::{root, small_scene};
use covert_twin::links::{Judging, SlotGains, Worst};
use covert_twin::plan::{Plan, Scheme};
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
                    Covertness::Bound => scene.irs.max_array_gain(),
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
