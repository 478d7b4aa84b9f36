//! The semidefinite relaxation of P3 and Algorithm 1 (built with the `sdr` feature).
#![cfg(feature = "sdr")]

use crate::common;

use nalgebra::{Complex, DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use covert_twin::plan::Extraction;
use covert_twin::planner::blocks::sdr;
use covert_twin::planner::sca::Outcome;
use covert_twin::planner::starts::circles;
use covert_twin::settings::{Covertness, SolverSettings};
use covert_twin::Scene;

fn random_complex(rng: &mut ChaCha8Rng) -> Complex<f64> {
    Complex::new(rng.random::<f64>() * 2.0 - 1.0, rng.random::<f64>() * 2.0 - 1.0)
}

/// A random PSD matrix of the given rank: Σ v vᴴ over `rank` random vectors.
fn random_psd(rng: &mut ChaCha8Rng, l: usize, rank: usize) -> DMatrix<Complex<f64>> {
    let mut w = DMatrix::zeros(l, l);
    for _ in 0..rank {
        let v = DVector::from_fn(l, |_, _| random_complex(rng));
        w += &v * v.adjoint();
    }
    w
}

#[test]
fn the_rank_one_gap_vanishes_only_for_rank_one() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for l in [2, 4, 8, 16] {
        for rank in 1..=l.min(4) {
            let w = random_psd(&mut rng, l, rank);
            let gap = sdr::rank_one_gap(&w);
            if rank == 1 {
                assert!(gap < 1e-9, "L {l}: gap {gap}");
            } else {
                assert!(gap > 1e-6, "L {l}, rank {rank}: gap {gap}");
            }
        }
    }
}

/// The PSD encoding clarabel receives: the solved W of a slot's relaxation is Hermitian,
/// positive semidefinite and has the unit diagonal it was given, with either covertness.
/// At L = 2 with one Willie, the relaxation has a closed form: the aligned phases are optimal
/// (Bob's |c₀| + |c₁| = 2, so his gain is 4) and W = uuᴴ for them.
#[test]
fn the_relaxed_w_is_hermitian_psd_with_unit_diagonal_and_matches_the_closed_form_at_l_2() {
    for covertness in [Covertness::Bound, Covertness::Exact] {
        let (scene, solver, slots) = small(covertness);
        for n in [0, 13, 27] {
            let problem = sdr::SlotObjective::new(&scene, &solver, &slots, n);
            let (w, _) = problem.relax(&solver, None).unwrap();
            assert!((&w - w.adjoint()).norm() <= 1e-9 * w.norm(), "{covertness:?} slot {n}: not Hermitian");
            let (values, _) = sdr::eigen(&w);
            assert!(values[0] >= -1e-6 * values[values.len() - 1], "{covertness:?} slot {n}: eigenvalues {values:?}");
            for i in 0..w.nrows() {
                assert!(
                    (w[(i, i)].re - 1.0).abs() <= 1e-6 && w[(i, i)].im == 0.0,
                    "{covertness:?} slot {n}: W[{i},{i}] = {}",
                    w[(i, i)]
                );
            }
        }
    }
    let text = common::small_scene_text(0.01).replace("lx = 5", "lx = 2").replace("ly = 6", "ly = 1");
    let text = two_ues(&text);
    let (scene, solver) = Scene::from_toml_str(&text, std::path::Path::new("l2.toml")).unwrap();
    let (_, slots) = circles::initial_point(&scene, &solver).unwrap();
    let s = &slots[5];
    let (w, _) = sdr::SlotObjective::new(&scene, &solver, &slots, 5).relax(&solver, None).unwrap();
    let lambda = scene.radio.propagation.wavelength_m;
    let u: Vec<Complex<f64>> = scene
        .irs
        .aligned_phases(&scene.ap, &s.q_r(), &scene.ues[s.ue], lambda)
        .iter()
        .map(|p| Complex::from_polar(1.0, *p))
        .collect();
    for i in 0..2 {
        for j in 0..2 {
            let want = u[i] * u[j].conj();
            // The objective is flat to second order at its optimum: clarabel's 10⁻⁶ on the
            // gap leaves the angle to ~10⁻³.
            assert!((w[(i, j)] - want).norm() <= 2e-3, "W[{i},{j}] = {} vs {want}", w[(i, j)]);
        }
    }
    let c = sdr::gain_vector(&scene, &s.q_r(), &scene.ues[s.ue]);
    let bob = (0..2)
        .flat_map(|i| (0..2).map(move |j| (i, j)))
        .map(|(i, j)| c[i] * w[(i, j)] * c[j].conj())
        .sum::<Complex<f64>>();
    assert!((bob.re - 4.0).abs() <= 1e-5 && bob.im.abs() <= 1e-9, "relaxed Bob gain {bob}");
}

/// The scene text with its UEs cut to the first two (one entry per line, as the fixture has).
fn two_ues(text: &str) -> String {
    let mut out = Vec::new();
    let mut kept = None;
    for line in text.lines() {
        match kept {
            None if line.starts_with("positions_m = [") => kept = Some(0),
            Some(k) if line.trim_start().starts_with('[') => {
                kept = Some(k + 1);
                if k >= 2 {
                    continue;
                }
            }
            Some(_) => kept = None,
            None => {}
        }
        out.push(line);
    }
    out.join("\n") + "\n"
}

/// A small scene (L = 4) and the initial point's slots.
fn small(covertness: Covertness) -> (Scene, SolverSettings, Vec<covert_twin::plan::Slot>) {
    let text = common::small_scene_text(0.01).replace("lx = 5", "lx = 2").replace("ly = 6", "ly = 2");
    let (scene, mut solver) = Scene::from_toml_str(&text, std::path::Path::new("small.toml")).unwrap();
    solver.covertness = covertness;
    let (_, slots) = circles::initial_point(&scene, &solver).unwrap();
    (scene, solver, slots)
}

#[test]
fn the_relaxation_bounds_every_feasible_rank_one_choice() {
    for covertness in [Covertness::Bound, Covertness::Exact] {
        let (scene, solver, slots) = small(covertness);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for n in [0, 13, 27] {
            let s = &slots[n];
            let mut outcome = Outcome::default();
            let (phases, report) = sdr::slot(&scene, &solver, &slots, n, &mut outcome);
            assert_eq!(phases.len(), 4);
            assert!(outcome.solves >= 1);
            // No choice of unit-modulus phases that keeps every Willie's leakage within the
            // aligned phases' does better than the relaxation (to clarabel's tolerance, 1e-6 on
            // the gap, relative here).
            let problem = sdr::SlotObjective::new(&scene, &solver, &slots, n);
            let (mut best, mut feasible) = (0.0_f64, 0);
            // Uniform phases, and the aligned ones perturbed (few uniform draws keep all four
            // leakages within the aligned phases').
            let aligned =
                scene.irs.aligned_phases(&scene.ap, &s.q_r(), &scene.ues[s.ue], scene.radio.propagation.wavelength_m);
            for i in 0..20_000 {
                let spread = [0.05, 0.2, 0.5, std::f64::consts::PI][i % 4];
                let candidate: Vec<f64> = aligned
                    .iter()
                    .map(|a| (a + spread * (2.0 * rng.random::<f64>() - 1.0)).rem_euclid(std::f64::consts::TAU))
                    .collect();
                if let Some(v) = problem.value(&candidate) {
                    best = best.max(v);
                    feasible += 1;
                }
            }
            assert!(
                feasible >= 10,
                "{covertness:?} slot {n}: only {feasible} random phases keep every leakage within the aligned phases'"
            );
            let relaxed = report.sdr_objective.expect("the relaxation solved");
            assert!(relaxed >= best * (1.0 - 1e-5), "{covertness:?} slot {n}: relaxation {relaxed} < feasible {best}");
            assert!(
                report.objective <= relaxed * (1.0 + 1e-5),
                "{covertness:?} slot {n}: chosen {} above the relaxation {relaxed} ({report:?})",
                report.objective
            );
            // The chosen phases are what the report says: feasible, with that objective.
            assert_eq!(problem.value(&phases), Some(report.objective), "{covertness:?} slot {n}");
        }
    }
}

#[test]
fn on_the_paper_scene_the_sdr_is_the_alignment_where_that_is_optimal() {
    let (scene, solver) = Scene::load(&common::root().join("scenes/paper.toml")).unwrap();
    let (_, slots) = circles::initial_point(&scene, &solver).unwrap();
    let problem_scene = scene.clone();
    for n in (0..scene.slots).step_by(50) {
        let s = &slots[n];
        let mut outcome = Outcome::default();
        let (phases, report) = sdr::slot(&problem_scene, &solver, &slots, n, &mut outcome);
        let l2 = scene.irs.aligned_gain();
        // Under the L² bound the leakage does not limit covertness: Bob's gain is L².
        let relaxed = report.sdr_bob_gain.expect("the relaxation solved");
        assert!((relaxed / l2 - 1.0).abs() < 1e-4, "slot {n}: relaxed Bob gain {relaxed}");
        assert!((report.bob_gain / l2 - 1.0).abs() < 1e-6, "slot {n}: Bob gain {}", report.bob_gain);
        assert_ne!(report.extraction, Extraction::Randomisation, "slot {n}: gap {:?}", report.gap);
        // And no Willie hears more than with the aligned phases.
        let aligned =
            scene.irs.aligned_phases(&scene.ap, &s.q_r(), &scene.ues[s.ue], scene.radio.propagation.wavelength_m);
        for m in (0..scene.ues.len()).filter(|&m| m != s.ue) {
            let c = sdr::gain_vector(&scene, &s.q_r(), &scene.ues[m]);
            assert!(
                scene.irs.array_factor(&c, &phases) <= scene.irs.array_factor(&c, &aligned) * (1.0 + 1e-9) + 1e-12,
                "slot {n}, Willie {m}"
            );
        }
    }
}

/// The planner's SDR (the Hermitian interior-point method) against the plan it made on
/// clarabel's PSD cone over the system OpenBLAS (tests/fixtures/sdr_openblas_small_l6.json):
/// a plan whose every slot solves the SDR (the exact leakage, L = 6) reaches that mAEE or
/// more. More, because clarabel's eigenvectors often out-leaked the aligned phases by more than
/// the extraction allows (the next test); slot by slot the phases are compared there.
#[test]
fn the_sdr_plans_at_least_as_well_as_on_clarabel_and_openblas() {
    #[derive(serde::Deserialize)]
    struct Reference {
        maee: f64,
    }
    let reference: Reference = serde_json::from_str(
        &std::fs::read_to_string(common::root().join("tests/fixtures/sdr_openblas_small_l6.json")).unwrap(),
    )
    .unwrap();
    let (scene, solver) = small_l6();
    let p = covert_twin::planner::plan(&scene, &solver, covert_twin::plan::Scheme::Cd, &mut []).unwrap();
    assert!(p.metrics.maee >= reference.maee * (1.0 - 1e-6), "{} against {}", p.metrics.maee, reference.maee);
    let solved: usize = p.history.iter().flat_map(|it| &it.blocks).map(|b| b.beam.len()).sum();
    assert!(solved >= scene.slots, "the SDR solved {solved} slots");
}

/// The small scene at L = 6, planned with one start, the exact leakage and the SDR.
fn small_l6() -> (Scene, SolverSettings) {
    let text = common::small_scene_text(0.01).replace("lx = 5", "lx = 3").replace("ly = 6", "ly = 2");
    let (scene, solver) = Scene::from_toml_str(&text, std::path::Path::new("small_l6.toml")).unwrap();
    (
        scene,
        SolverSettings { starts: 1, beam: covert_twin::settings::Beam::Sdr, covertness: Covertness::Exact, ..solver },
    )
}

/// On every slot of an SDR plan, Algorithm 1 with the Hermitian interior-point method against
/// clarabel's PSD cone (crates/lapack-src under it): the relaxation's value agrees to
/// clarabel's tolerance and is not lower, the chosen phases do at least as well, and they are
/// the same phases up to their common rotation wherever both took the same extraction. They
/// do better where clarabel's eigenvector, its rows held to 10⁻⁶, out-leaks the aligned phases
/// by more than the extraction allows and the slot falls back to them.
#[test]
fn on_every_slot_of_a_plan_the_hermitian_sdr_matches_clarabels() {
    let (scene, solver) = small_l6();
    let p = covert_twin::planner::plan(&scene, &solver, covert_twin::plan::Scheme::Cd, &mut []).unwrap();
    let (mut cost, mut better) = ([0.0, 0.0], 0);
    for n in 0..p.slots.len() {
        let mut run = |relax: sdr::Relax, k: usize| {
            let mut outcome = Outcome::default();
            let r = sdr::slot_with(&scene, &solver, &p.slots, n, &mut outcome, relax);
            cost[k] += outcome.ipm_iterations as f64;
            r
        };
        let (phases, report) = run(sdr::SlotObjective::relax, 0);
        let (reference_phases, reference) = run(sdr::SlotObjective::relax_clarabel, 1);
        let (relaxed, reference_relaxed) = (report.sdr_objective.unwrap(), reference.sdr_objective.unwrap());
        assert!(
            (relaxed / reference_relaxed - 1.0).abs() < 1e-4 && relaxed >= reference_relaxed * (1.0 - 1e-6),
            "slot {n}: relaxation {relaxed} against clarabel's {reference_relaxed}"
        );
        // Gaussian draws from two slightly different W land slightly apart.
        let slack = if report.extraction == Extraction::Randomisation { 1e-3 } else { 1e-6 };
        assert!(
            report.objective >= reference.objective * (1.0 - slack),
            "slot {n}: {} against clarabel's {} ({:?})",
            report.objective,
            reference.objective,
            report.extraction
        );
        better += (report.objective > reference.objective * (1.0 + 1e-3)) as usize;
        if report.extraction == reference.extraction && report.extraction != Extraction::Randomisation {
            let d = sdr::phase_distance(&phases, &reference_phases);
            assert!(d < 1e-3, "slot {n}: phases {d} rad apart ({:?})", report.extraction);
        }
    }
    assert!(cost[0] > 0.0 && cost[1] > 0.0, "both solvers ran: {cost:?}");
    eprintln!("{better} of {} slots do better than with clarabel's relaxation", p.slots.len());
}
