//! The position margin of covertness (`solver.position_margin_m`): its worst-case gains bound
//! every displacement within the margin, and an exact-leakage plan made with a margin at least
//! the twin's waypoint deviation stays covert at the flown positions.

mod common;

use common::{root, small_scene};
use covert_twin::links::{SlotGains, Worst};
use covert_twin::planner;
use covert_twin::plan::Scheme;
use covert_twin::verify;
use covert_twin::settings::Covertness;
use covert_twin::twin::{self, flight::waypoint_deviation_m, Options};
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

/// Monte Carlo: at random UAV positions and phases, no displacement of both UAVs within r
/// gives a larger cascaded gain or array factor, or a smaller jamming gain, than [`Worst`].
#[test]
fn worst_case_gains_bound_every_displacement_within_the_margin() {
    let scene = Scene::load(&root().join("scenes/paper.toml")).unwrap();
    assert_eq!(scene.solver.position_margin_m, 0.0);
    let lambda = scene.radio.propagation.wavelength_m;
    let mut rng = rand::rngs::StdRng::seed_from_u64(21);
    for case in 0..40 {
        let q_r = Vector3::new(rng.random_range(-150.0..150.0), rng.random_range(-150.0..150.0), 50.0);
        let q_j = Vector3::new(rng.random_range(-150.0..150.0), rng.random_range(-150.0..150.0), 50.0);
        // Aligned to a random Bob (so that every other UE sits in a sidelobe or a null, where
        // the exact leakage is most sensitive), or random phases.
        let phases: Vec<f64> = if case % 2 == 0 {
            scene.irs.aligned_phases(&scene.ap, &q_r, &scene.ues[case % scene.ues.len()], lambda)
        } else {
            (0..scene.irs.elements()).map(|_| rng.random_range(0.0..std::f64::consts::TAU)).collect()
        };
        for r in [0.001, 0.0075, 0.05, 0.5, 5.0] {
            let nominal = SlotGains::with_phases(&scene, &q_r, &q_j, &phases, covert_twin::links::Judging::of(&scene.solver));
            let worst = Worst::new(&scene, &q_r, &q_j, &nominal.array, r);
            for k in 0..scene.ues.len() {
                assert!(worst.array[k] >= nominal.array[k] && worst.cascaded[k] >= nominal.cascaded[k] && worst.jam[k] <= nominal.jam[k]);
            }
            for _ in 0..200 {
                let moved = SlotGains::with_phases(&scene, &(q_r + in_ball(&mut rng, r)), &(q_j + in_ball(&mut rng, r)), &phases, covert_twin::links::Judging::of(&scene.solver));
                for k in 0..scene.ues.len() {
                    assert!(moved.array[k] <= worst.array[k] * (1.0 + 1e-9) + 1e-12, "r {r}: array {} > worst {}", moved.array[k], worst.array[k]);
                    assert!(moved.cascaded[k] <= worst.cascaded[k] * (1.0 + 1e-12), "r {r}: cascaded");
                    assert!(moved.jam[k] >= worst.jam[k] * (1.0 - 1e-12), "r {r}: jam");
                }
            }
        }
        // No margin, no change.
        let nominal = SlotGains::with_phases(&scene, &q_r, &q_j, &phases, covert_twin::links::Judging::of(&scene.solver));
        let tiny = Worst::new(&scene, &q_r, &q_j, &nominal.array, 1e-12);
        for k in 0..scene.ues.len() {
            assert!((tiny.array[k] - nominal.array[k]).abs() <= 1e-6 * (1.0 + nominal.array[k]));
        }
    }
}

/// The finding behind the margin: the twin's reference passes up to a_max·δt²/8 from each
/// waypoint, where an exact-leakage plan made at the waypoints leaks more than planned. Made
/// with a margin of that deviation, the plan verifies against it (C7r) and every flown slot
/// keeps the exact ζ* ≥ 1 − ε; claiming a margin it was not made for fails C7r.
#[test]
fn exact_plan_with_a_position_margin_stays_covert_as_flown() {
    let mut scene = small_scene(0.01);
    scene.solver.covertness = Covertness::Exact;
    let deviation = waypoint_deviation_m(&scene);
    let options = Options { trials: Some(500), ..Default::default() };

    let nominal = planner::plan(&scene, Scheme::Cd, &mut []).unwrap();
    let (report, _) = twin::simulate(&scene, &nominal, options).unwrap();
    let off = report.slots.iter().map(|s| (Vector3::from(s.q_r_planned) - Vector3::from(s.q_r_flown)).norm()).fold(0.0, f64::max);
    assert!(off <= deviation + report.summary.max_tracking_error_m + 1e-9, "flown {off} m from a waypoint, bound {deviation} m");
    assert!(report.summary.exact_covert_slot_fraction < 1.0, "the margin-free exact plan no longer falls short as flown: revisit the margin's docs");

    let mut claimed = nominal.clone();
    claimed.solver.position_margin_m = deviation;
    let v = verify::verify(&scene, &claimed);
    assert!(!v.passed && v.failures().any(|c| c.name == "C7r covertness (position margin)"));

    let mut robust_scene = scene.clone();
    robust_scene.solver.position_margin_m = deviation;
    let robust = planner::plan(&robust_scene, Scheme::Cd, &mut []).unwrap();
    let v = verify::verify(&scene, &robust);
    assert!(v.passed, "{:?}", v.failures().collect::<Vec<_>>());
    assert!(v.checks.iter().any(|c| c.name == "C7r covertness (position margin)" && c.required));
    let (report, _) = twin::simulate(&scene, &robust, options).unwrap();
    assert_eq!(report.summary.exact_covert_slot_fraction, 1.0, "least exact ζ* flown {}", report.summary.min_zeta_exact);
    assert!(robust.metrics.maee < nominal.metrics.maee && robust.metrics.maee > 0.5 * nominal.metrics.maee);
}
