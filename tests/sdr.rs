//! The semidefinite relaxation of P3 and Algorithm 1 (built with the `sdr` feature).
#![cfg(feature = "sdr")]

mod common;

use nalgebra::{Complex, DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use covert_twin::plan::Extraction;
use covert_twin::planner::sca::Outcome;
use covert_twin::planner::blocks::sdr;
use covert_twin::planner::starts::circles;
use covert_twin::settings::Covertness;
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
fn the_real_embedding_matches_the_complex_matrix() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for l in [1, 2, 5, 9] {
        let a = DMatrix::from_fn(l, l, |_, _| random_complex(&mut rng));
        let w = &a + a.adjoint(); // Hermitian, indefinite
        let x = sdr::embed(&w);
        assert!((x.clone() - x.transpose()).norm() < 1e-12, "symmetric");
        for _ in 0..20 {
            let v = DVector::from_fn(l, |_, _| random_complex(&mut rng));
            let quad = (v.adjoint() * &w * &v)[(0, 0)];
            let real = DVector::from_fn(2 * l, |i, _| if i < l { v[i].re } else { v[i - l].im });
            let embedded = (real.transpose() * &x * &real)[(0, 0)];
            assert!(quad.im.abs() < 1e-9 * (1.0 + quad.re.abs()));
            assert!((quad.re - embedded).abs() < 1e-9 * (1.0 + quad.re.abs()), "vᴴWv {quad} vs embedded {embedded}");
        }
        // The embedding's eigenvalues are W's, each twice: X ⪰ 0 ⇔ W ⪰ 0.
        let (mut we, _) = sdr::eigen(&w);
        we.extend(we.clone());
        we.sort_by(f64::total_cmp);
        let mut xe: Vec<f64> = nalgebra::SymmetricEigen::new(x).eigenvalues.iter().copied().collect();
        xe.sort_by(f64::total_cmp);
        for (a, b) in we.iter().zip(&xe) {
            assert!((a - b).abs() < 1e-9 * (1.0 + a.abs()), "{we:?} vs {xe:?}");
        }
    }
}

#[test]
fn lemma_1_rank_one_iff_the_smaller_eigenvalues_vanish() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for l in [2, 4, 8, 16] {
        for rank in 1..=l.min(4) {
            let w = random_psd(&mut rng, l, rank);
            let one = sdr::lemma1_rank_one(&w, 1e-9);
            assert_eq!(one, rank == 1, "L {l}, rank {rank}");
            let gap = sdr::rank_one_gap(&w);
            if rank == 1 {
                assert!(gap < 1e-9, "gap {gap}");
            } else {
                assert!(gap > 1e-6, "gap {gap}");
            }
        }
    }
}

/// A small scene (L = 4) and the initial point's slots.
fn small(covertness: Covertness) -> (Scene, Vec<covert_twin::plan::Slot>) {
    let text = common::small_scene_text(0.01).replace("lx = 5", "lx = 2").replace("ly = 6", "ly = 2");
    let mut scene = Scene::from_toml_str(&text, std::path::Path::new("small.toml")).unwrap();
    scene.solver.covertness = covertness;
    let (_, slots) = circles::initial_point(&scene).unwrap();
    (scene, slots)
}

#[test]
fn the_relaxation_bounds_every_feasible_rank_one_choice() {
    for covertness in [Covertness::Bound, Covertness::Exact] {
        let (scene, slots) = small(covertness);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for n in [0, 13, 27] {
            let s = &slots[n];
            let mut outcome = Outcome::default();
            let (phases, report) = sdr::slot(&scene, n, s, &mut outcome).unwrap();
            assert_eq!(phases.len(), 4);
            assert!(outcome.solves >= 1);
            // No choice of unit-modulus phases that keeps every Willie's leakage within the
            // aligned phases' does better than the relaxation (to clarabel's tolerance, 1e-6 on
            // the gap, relative here).
            let problem = sdr::SlotObjective::new(&scene, s);
            let mut best: f64 = 0.0;
            for _ in 0..20_000 {
                let candidate: Vec<f64> = (0..4).map(|_| rng.random::<f64>() * std::f64::consts::TAU).collect();
                if let Some(v) = problem.value(&candidate) {
                    best = best.max(v);
                }
            }
            let relaxed = report.sdr_objective.expect("the relaxation solved");
            assert!(relaxed >= best * (1.0 - 1e-5), "{covertness:?} slot {n}: relaxation {relaxed} < feasible {best}");
            assert!(report.objective >= report.aligned_objective * (1.0 - 1e-9));
            assert!(report.objective <= relaxed * (1.0 + 1e-5), "{covertness:?} slot {n}: chosen {} above the relaxation {relaxed} ({report:?})", report.objective);
        }
    }
}

#[test]
fn on_the_paper_scene_the_sdr_is_the_alignment_where_that_is_optimal() {
    let scene = Scene::load(&common::root().join("scenes/paper.toml")).unwrap();
    let (_, slots) = circles::initial_point(&scene).unwrap();
    let problem_scene = scene.clone();
    for n in (0..scene.slots).step_by(50) {
        let s = &slots[n];
        let mut outcome = Outcome::default();
        let (phases, report) = sdr::slot(&problem_scene, n, s, &mut outcome).unwrap();
        let l2 = scene.irs.max_array_gain();
        // Under the L² bound the leakage does not limit covertness: Bob's gain is L².
        let relaxed = report.sdr_bob_gain.expect("the relaxation solved");
        assert!((relaxed / l2 - 1.0).abs() < 1e-4, "slot {n}: relaxed Bob gain {relaxed}");
        assert!((report.bob_gain / l2 - 1.0).abs() < 1e-6, "slot {n}: Bob gain {}", report.bob_gain);
        assert_ne!(report.extraction, Extraction::Randomisation, "slot {n}: gap {:?}", report.gap);
        // And no Willie hears more than with the aligned phases.
        let aligned = scene.irs.aligned_phases(&scene.ap, &s.q_r(), &scene.ues[s.ue], scene.radio.propagation.wavelength_m);
        for m in (0..scene.ues.len()).filter(|&m| m != s.ue) {
            let c = sdr::gain_vector(&scene, &s.q_r(), &scene.ues[m]);
            assert!(sdr::gain(&c, &phases) <= sdr::gain(&c, &aligned) * (1.0 + 1e-9) + 1e-12, "slot {n}, Willie {m}");
        }
    }
}
