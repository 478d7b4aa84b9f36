//! A real surface (issue 38): phases on a grid of 2^b levels, an amplitude that depends on the
//! phase (Abeywickrama et al., IEEE TCOM 2020), the hardware's phase errors; one reflection
//! coefficient for the planner, verify and the twin.

use crate::common;

use std::f64::consts::PI;
use std::path::Path;

use common::small_scene_text;
use covert_twin::model::irs::{Amplitude, Irs, Surface};
use covert_twin::plan::Scheme;
use covert_twin::twin::{self, Options};
use covert_twin::{planner, verify, Scene};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const LAMBDA: f64 = 1e-3;

fn irs(side: usize, surface: Surface) -> Irs {
    Irs { lx: side, ly: side, spacing_x_m: LAMBDA / 2.0, spacing_y_m: LAMBDA / 2.0, surface }
}

fn bits(b: u32) -> Surface {
    Surface { phase_bits: Some(b), ..Surface::default() }
}

const PRACTICAL: Amplitude = Amplitude::Practical { beta_min: 0.2, phase_offset_rad: 0.43 * PI, steepness: 1.6 };

/// A UIRS 50 m up somewhere over a 200 m zone, with the AP at the origin and a ground point.
fn geometry(rng: &mut ChaCha8Rng) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let mut ground = || Vector3::new(rng.random_range(-200.0..200.0), rng.random_range(-200.0..200.0), 0.0);
    let q_r = ground() + Vector3::new(0.0, 0.0, 50.0);
    (Vector3::zeros(), q_r, ground())
}

#[test]
fn issue_38_the_amplitude_model_is_its_formula() {
    let (beta_min, phi, alpha) = (0.2, 0.43 * PI, 1.6);
    for i in 0..100 {
        let theta = 2.0 * PI * i as f64 / 100.0;
        let formula = (1.0 - beta_min) * (((theta - phi).sin() + 1.0) / 2.0).powf(alpha) + beta_min;
        assert!((PRACTICAL.at(theta) - formula).abs() < 1e-15, "θ = {theta}");
    }
    assert!((PRACTICAL.at(phi + PI / 2.0) - 1.0).abs() < 1e-12, "full reflection at φ + π/2");
    assert!((PRACTICAL.at(phi - PI / 2.0) - beta_min).abs() < 1e-12, "β_min at φ − π/2");
    assert_eq!(Amplitude::Ideal.at(1.234), 1.0);
}

/// Commanded phases snap to the grid, and the co-phased phases lie on it.
#[test]
fn issue_38_quantised_phases_are_on_the_grid() {
    let mut rng = ChaCha8Rng::seed_from_u64(38);
    for b in 1..=8 {
        let surface = irs(6, bits(b));
        let step = 2.0 * PI / f64::from(1u32 << b);
        let commanded: Vec<f64> = (0..36).map(|_| rng.random_range(-10.0..10.0)).collect();
        let set = surface.on_grid(&commanded);
        assert!(surface.is_on_grid(&set));
        for (c, s) in commanded.iter().zip(&set) {
            let off = (c - s).rem_euclid(2.0 * PI);
            assert!(off.min(2.0 * PI - off) <= step / 2.0 + 1e-12, "{b} bits: {c} set to {s}");
            assert!((0.0..2.0 * PI).contains(s));
        }
        let (q_a, q_r, q_k) = geometry(&mut rng);
        assert!(surface.is_on_grid(&surface.aligned_phases(&q_a, &q_r, &q_k, LAMBDA)));
        assert!(!surface.is_on_grid(&[step / 3.0]), "a phase between levels is off the grid");
    }
}

/// |e_mᴴΦe_a|² ≤ leakage_bound for any commanded phases on any surface, the hardware's phase
/// errors included.
#[test]
fn issue_38_the_leakage_bound_holds_for_random_discrete_phase_vectors() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for b in [1, 2, 3, 8] {
        for amplitude in [Amplitude::Ideal, PRACTICAL] {
            let surface = Surface { amplitude, phase_error_std_rad: 0.3, phase_error_seed: Some(5), ..bits(b) };
            let s = irs(8, surface);
            for _ in 0..200 {
                let (q_a, q_r, q_m) = geometry(&mut rng);
                let phases: Vec<f64> = (0..64).map(|_| rng.random_range(0.0..2.0 * PI)).collect();
                let leak = s.array_gain(&s.on_grid(&phases), &q_a, &q_r, &q_m, LAMBDA);
                assert!(leak <= s.leakage_bound() * (1.0 + 1e-12), "{b} bits: {leak} > {}", s.leakage_bound());
                let aligned = s.array_gain(&s.aligned_phases(&q_a, &q_r, &q_m, LAMBDA), &q_a, &q_r, &q_m, LAMBDA);
                assert!(aligned <= s.leakage_bound() * (1.0 + 1e-12));
            }
        }
    }
}

/// The co-phased gain of a b-bit surface never loses more than the closed form's
/// −20·log10(sin(π/2^b)/(π/2^b)) (the mean over the common offset, which the search
/// maximises), and for L = 100 and above its median loss over random geometries is within
/// 0.3 dB of it (where the phases across the array nearly agree, the right offset loses far
/// less). Never below the aligned gain the planner's surrogates take (a lower bound, with a
/// practical amplitude too).
#[test]
fn issue_38_aligned_gain_loss_is_within_0_3_db_of_the_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(100);
    for side in [10, 16] {
        for b in 1..=3 {
            let s = irs(side, bits(b));
            let l = (side * side) as f64;
            let x = PI / f64::from(1u32 << b);
            let closed_db = -20.0 * (x.sin() / x).log10();
            let mut losses: Vec<f64> = (0..101)
                .map(|_| {
                    let (q_a, q_r, q_k) = geometry(&mut rng);
                    let gain = s.array_gain(&s.aligned_phases(&q_a, &q_r, &q_k, LAMBDA), &q_a, &q_r, &q_k, LAMBDA);
                    assert!(gain >= s.aligned_gain() * (1.0 - 1e-12), "below the surrogates' bound");
                    10.0 * (l * l / gain).log10()
                })
                .collect();
            losses.sort_by(f64::total_cmp);
            assert!(losses[100] <= closed_db + 1e-9, "L = {l}, {b} bits: {} dB > {closed_db}", losses[100]);
            let median = losses[50];
            assert!(
                (median - closed_db).abs() <= 0.3,
                "L = {l}, {b} bits: median {median:.3} dB against {closed_db:.3}"
            );
            let practical = irs(side, Surface { amplitude: PRACTICAL, ..bits(b) });
            for _ in 0..50 {
                let (q_a, q_r, q_k) = geometry(&mut rng);
                let p = &practical;
                let gain = p.array_gain(&p.aligned_phases(&q_a, &q_r, &q_k, LAMBDA), &q_a, &q_r, &q_k, LAMBDA);
                assert!(gain >= p.aligned_gain() * (1.0 - 1e-12), "practical, {b} bits: {gain} < {}", p.aligned_gain());
            }
        }
    }
}

fn small_with(irs_keys: &str, extra: &str) -> (Scene, covert_twin::settings::SolverSettings) {
    let text = small_scene_text(0.01).replacen("[irs]\n", &format!("[irs]\n{irs_keys}"), 1) + extra;
    Scene::from_toml_str(&text, Path::new("surface.toml")).unwrap()
}

/// A 1-, 2- and 3-bit small scene plans, verifies (its phases on the grid) and flies covert
/// in every slot as flown over the slot; mAEE rises with the bits toward the continuous plan.
#[test]
fn issue_38_discrete_surfaces_plan_verify_and_fly_covert() {
    let mut worth = Vec::new();
    for keys in ["phase_bits = 1\n", "phase_bits = 2\n", "phase_bits = 3\n", ""] {
        let (scene, solver) = small_with(keys, "");
        let p = planner::plan(&scene, &solver, Scheme::Jtcd, &mut []).unwrap();
        let v = verify::verify(&scene, &p);
        assert!(v.passed, "{keys}: {}", v.to_text());
        assert!(p.slots.iter().all(|s| scene.irs.is_on_grid(&s.irs_phases)));
        let (report, _) = twin::simulate(&scene, &p, Options { trials: Some(200), ..Options::default() }).unwrap();
        assert_eq!(report.summary.exact_covert_slot_fraction, 1.0, "{keys}");
        assert_eq!(report.surface.is_some(), !keys.is_empty());
        worth.push(p.metrics.maee);
    }
    assert!(worth.windows(2).all(|w| w[0] < w[1]), "mAEE rises with the bits: {worth:?}");
    // A phase nudged off the grid is refused by C5.
    let (scene, solver) = small_with("phase_bits = 2\n", "");
    let mut p = planner::plan(&scene, &solver, Scheme::Cd, &mut []).unwrap();
    p.slots[3].irs_phases[0] += 0.1;
    assert!(verify::verify(&scene, &p).failures().any(|c| c.name == "C5 IRS phases"));
}

/// An ideal-surface plan flown on a 1-bit surface (`[simulation.surface]`, no plan input): the
/// report says the surface is not the plan's, how much gain Bob lost (near the closed form's
/// 3.9 dB), and names the slots whose covertness breaks, if any.
#[test]
fn issue_38_an_ideal_plan_flown_on_a_1_bit_surface_reports_the_gain_lost() {
    let (ideal, solver) = small_with("", "");
    let (mismatched, _) = small_with("", "\n[simulation.surface]\nphase_bits = 1\n");
    assert_eq!(ideal.fingerprint(), mismatched.fingerprint(), "the flown surface is no plan input");
    let (explicit, _) = small_with("amplitude = { model = \"ideal\" }\n", "");
    assert_eq!(ideal.fingerprint(), explicit.fingerprint(), "an ideal surface keeps the scene's fingerprint");
    let p = planner::plan(&ideal, &solver, Scheme::Jtcd, &mut []).unwrap();
    let options = Options { trials: Some(200), ..Options::default() };
    let (report, _) = twin::simulate(&mismatched, &p, options).unwrap();
    let s = report.surface.as_ref().expect("a surface other than the ideal one is reported");
    assert!(s.mismatch);
    assert!((2.5..5.5).contains(&s.mean_bob_gain_loss_db), "{}", s.mean_bob_gain_loss_db);
    let text = report.to_text();
    assert!(text.contains("surface flown: 1-bit phases") && text.contains("not the plan's"), "{text}");
    let short: Vec<usize> = report
        .slots
        .iter()
        .filter(|r| r.willies.iter().any(|w| w.zeta_exact < 1.0 - ideal.epsilon))
        .map(|r| r.slot)
        .collect();
    assert_eq!(s.zeta_short_slots, short);
    let (same, _) = twin::simulate(&ideal, &p, options).unwrap();
    assert!(same.surface.is_none() && report.summary.maee_flown < same.summary.maee_flown);
}

/// The hardware's phase errors are the twin's alone: a plan is the same with them or without,
/// the twin flies them (Bob loses gain), and the same seed draws the same errors.
#[test]
fn issue_38_phase_errors_are_flown_by_the_twin_from_its_seed() {
    let (clean, solver) = small_with("phase_bits = 2\n", "");
    let (noisy, _) = small_with("phase_bits = 2\nphase_error_std_rad = 0.5\n", "");
    assert_ne!(clean.fingerprint(), noisy.fingerprint(), "the hardware's error is among a plan's inputs");
    let p = planner::plan(&clean, &solver, Scheme::Cd, &mut []).unwrap();
    let q = planner::plan(&noisy, &solver, Scheme::Cd, &mut []).unwrap();
    assert_eq!(p.slots, q.slots, "the planner cannot know the errors");
    let options = Options { trials: Some(50), ..Options::default() };
    let loss = |scene: &Scene, seed: u64| {
        let (r, _) = twin::simulate(scene, &q_for(scene, &q), Options { seed: Some(seed), ..options }).unwrap();
        r.surface.unwrap().mean_bob_gain_loss_db
    };
    let (without, with) = (loss(&clean, 1), loss(&noisy, 1));
    assert!(with > without + 0.1, "{with} dB with errors against {without} dB without");
    assert_eq!(loss(&noisy, 1), with, "one seed, one draw of the errors");
    assert_ne!(loss(&noisy, 2), with, "another seed, other errors");
}

/// `plan` stamped as `scene`'s (the same slots, planned for another fingerprint).
fn q_for(scene: &Scene, plan: &covert_twin::plan::Plan) -> covert_twin::plan::Plan {
    let mut p = plan.clone();
    p.scene_fingerprint = scene.fingerprint();
    p.scene_inputs = scene.plan_inputs();
    p
}
