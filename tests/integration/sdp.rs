//! The Hermitian interior-point method of `src/sdp.rs` on programs whose optimum is known in
//! closed form, and on a slot where it once stalled.

use nalgebra::{Complex, DVector};

use covert_twin::sdp::{Limits, Matrix, Program, Row};

/// max ⟨C, X⟩ s.t. diag(X) = 1 for C = ccᴴ with unit-modulus c: X = ccᴴ, value n².
#[test]
fn a_rank_one_objective_under_a_unit_diagonal_is_aligned() {
    let n = 5;
    let cv = DVector::from_fn(n, |i, _| Complex::from_polar(1.0, 0.7 * i as f64 + 0.3));
    let program = Program {
        n,
        scalars: 0,
        objective: &cv * cv.adjoint(),
        scalar_objective: Vec::new(),
        rows: (0..n).map(|j| Row { matrix: Some(Matrix::Diagonal(j)), scalars: Vec::new(), rhs: 1.0 }).collect(),
    };
    let s = program.solve(&Limits { tolerance: 1e-9, reduced: 1e-6, max_iterations: 100 }).unwrap();
    assert!(!s.almost);
    assert!((s.objective - (n * n) as f64).abs() < 1e-6, "{}", s.objective);
    let want = &cv * cv.adjoint();
    assert!((&s.x - want).norm() < 1e-4, "{}", s.x);
}

/// n = 2, c = b = (1, 1): ⟨ccᴴ, X⟩ = 2 + 2 Re X₁₂ under ⟨bbᴴ, X⟩ + s = 3, s ≥ 0, i.e.
/// Re X₁₂ ≤ ½: the optimum is 3, with the leakage row tight.
#[test]
fn a_rank_one_row_with_a_slack_binds_at_its_bound() {
    let one = DVector::from_element(2, Complex::new(1.0, 0.0));
    let mut rows: Vec<Row> =
        (0..2).map(|j| Row { matrix: Some(Matrix::Diagonal(j)), scalars: Vec::new(), rhs: 1.0 }).collect();
    rows.push(Row { matrix: Some(Matrix::RankOne(1.0, one.clone())), scalars: vec![(0, 1.0)], rhs: 3.0 });
    let program = Program { n: 2, scalars: 1, objective: &one * one.adjoint(), scalar_objective: vec![0.0], rows };
    let s = program.solve(&Limits { tolerance: 1e-9, reduced: 1e-6, max_iterations: 100 }).unwrap();
    assert!((s.objective - 3.0).abs() < 1e-6, "{}", s.objective);
    assert!((s.x[(0, 1)].re - 0.5).abs() < 1e-6 && s.scalars[0].abs() < 1e-6, "{} {}", s.x, s.scalars);
    assert!(s.x.symmetric_eigenvalues().min() > -1e-9);
}

/// Regression (issue 18): the Hermitian SDR of slot 73 of the paper scene's CD plan (exact
/// leakage, `--blocks paper --starts 1 --beam sdr`), saved as the beam block built it. Near
/// its rank-one optimum the Schur complement is ill-conditioned and the primal residual climbs
/// again after its low (≈ 4·10⁻⁶, then 10⁻⁴ when the solve stalls): the solve failed and the
/// slot fell back to clarabel, 2.4 s against 20 ms. It must keep its best iterate. Its rows,
/// PSD-ness and objective are recomputed here.
#[test]
#[cfg(feature = "sdr")]
fn issue_18_a_stalled_hermitian_sdr_keeps_its_best_iterate() {
    let program: Program = serde_json::from_str(include_str!("../fixtures/sdp_stall_paper_cd_slot73.json")).unwrap();
    let limits = covert_twin::planner::blocks::sdr::HERMITIAN_LIMITS;
    let s = program.solve(&limits).unwrap_or_else(|e| panic!("{e}"));
    let residual: Vec<f64> = program
        .rows
        .iter()
        .map(|r| {
            let matrix = match &r.matrix {
                None => 0.0,
                Some(Matrix::Diagonal(j)) => s.x[(*j, *j)].re,
                Some(Matrix::RankOne(w, a)) => w * (a.adjoint() * &s.x * a)[0].re,
            };
            r.rhs - matrix - r.scalars.iter().map(|(k, g)| g * s.scalars[*k]).sum::<f64>()
        })
        .collect();
    let b = program.rows.iter().map(|r| r.rhs * r.rhs).sum::<f64>().sqrt();
    let relative = residual.iter().map(|v| v * v).sum::<f64>().sqrt() / (1.0 + b);
    assert!(relative <= limits.reduced, "relative primal residual {relative:.1e}");
    assert!(s.x.symmetric_eigenvalues().min() > -1e-9 && s.scalars.min() >= 0.0);
    let objective = (program.objective.adjoint() * &s.x).trace().re
        + program.scalar_objective.iter().zip(s.scalars.iter()).map(|(c, x)| c * x).sum::<f64>();
    assert!((objective / s.objective - 1.0).abs() < 1e-12, "{objective} against {}", s.objective);
}
