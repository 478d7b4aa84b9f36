//! A primal–dual interior-point method for small complex Hermitian semidefinite programs with
//! a few nonnegative scalars, the shape of the SDR of P3:
//!
//! ```text
//! maximise ⟨C, X⟩ + cᵀx   s.t.  ⟨A_i, X⟩ + g_iᵀx = b_i,  X ⪰ 0 (n×n Hermitian),  x ≥ 0,
//! ```
//!
//! with ⟨A, X⟩ = Re tr(AX) and each A_i a diagonal entry E_jj or a rank-one w·aaᴴ.
//!
//! Why by hand: clarabel (the only conic solver in Rust) takes a complex n×n matrix as its real
//! 2n×2n embedding, and its KKT system carries the cone's dense block of side n(2n + 1)
//! (1 830 at n = 30). Here the Newton system is the m×m Schur
//! complement (m rows), which the diagonal and rank-one structure forms in O((m + n)·n²)
//! (Helmberg, Rendl, Vanderbei and Wolkowicz's observation for max-cut). The direction is
//! HKM (Helmberg–Rendl–Vanderbei–Wolkowicz, Kojima–Shindoh–Hara, Monteiro), with Mehrotra's
//! predictor–corrector, from SDPT3's infeasible starting point. The dual is
//!
//! ```text
//! minimise bᵀy   s.t.  Σ y_i A_i − C = Z ⪰ 0,  Gᵀy − c = z ≥ 0,
//! ```
//!
//! and a solve stops when the primal and dual residuals and the gap, each relative, are below
//! the tolerance. No infeasibility certificate: a program that has no optimum ends without
//! converging, as an error.

use nalgebra::{Cholesky, Complex, DMatrix, DVector};

type C64 = Complex<f64>;

/// A row's matrix A_i in ⟨A_i, X⟩.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum Matrix {
    /// E_jj: ⟨E_jj, X⟩ = X_jj.
    Diagonal(usize),
    /// w·aaᴴ: ⟨w·aaᴴ, X⟩ = w·aᴴXa.
    RankOne(f64, DVector<C64>),
}

/// One equality row: ⟨A, X⟩ + Σ g_k x_k = b.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Row {
    pub matrix: Option<Matrix>,
    pub scalars: Vec<(usize, f64)>,
    pub rhs: f64,
}

/// The program: X is n×n, x has `scalars` entries. Serialisable, so that a solve can be kept
/// as a test's fixture.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Program {
    pub n: usize,
    pub scalars: usize,
    /// C, Hermitian.
    pub objective: DMatrix<C64>,
    /// c.
    pub scalar_objective: Vec<f64>,
    pub rows: Vec<Row>,
}

/// When a solve ends: every relative measure below `tolerance`; or, after `max_iterations`, a
/// stall or a numerical failure, with its best iterate (the smallest worst measure) if that is
/// below `reduced` (flagged as inexact). Near a rank-one optimum the Schur complement is
/// ill-conditioned and the primal residual can climb again after its low: the best iterate,
/// not the last, is the answer then.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    pub tolerance: f64,
    pub reduced: f64,
    pub max_iterations: u32,
}

#[derive(Debug, Clone)]
pub struct Solution {
    pub x: DMatrix<C64>,
    pub scalars: DVector<f64>,
    /// ⟨C, X⟩ + cᵀx.
    pub objective: f64,
    pub iterations: u32,
    /// Whether only the reduced tolerance was reached.
    pub almost: bool,
}

#[derive(Debug, Clone, thiserror::Error)]
#[error("the Hermitian SDP did not converge in {iterations} iterations ({why}): relative primal residual {primal:.1e}, dual {dual:.1e}, gap {gap:.1e}")]
pub struct NotConverged {
    pub iterations: u32,
    pub why: &'static str,
    pub primal: f64,
    pub dual: f64,
    pub gap: f64,
}

/// Iterations without progress after which a solve stops.
const STALL: u32 = 5;

/// Re tr(AB) for Hermitian B.
fn inner(a: &DMatrix<C64>, b: &DMatrix<C64>) -> f64 {
    a.iter().zip(b.iter()).map(|(x, y)| x.re * y.re + x.im * y.im).sum()
}

fn hermitian_part(m: &DMatrix<C64>) -> DMatrix<C64> {
    (m + m.adjoint()) * C64::new(0.5, 0.0)
}

impl Program {
    fn m(&self) -> usize {
        self.rows.len()
    }

    /// 𝒜(Y)_i = ⟨A_i, Y⟩ (Re tr, for any square Y).
    fn apply(&self, y: &DMatrix<C64>) -> DVector<f64> {
        DVector::from_iterator(
            self.m(),
            self.rows.iter().map(|r| match &r.matrix {
                None => 0.0,
                Some(Matrix::Diagonal(j)) => y[(*j, *j)].re,
                Some(Matrix::RankOne(w, a)) => w * a.dotc(&(y * a)).re,
            }),
        )
    }

    /// 𝒜*(y) = Σ y_i A_i.
    fn adjoint(&self, y: &DVector<f64>) -> DMatrix<C64> {
        let mut out = DMatrix::zeros(self.n, self.n);
        for (r, yi) in self.rows.iter().zip(y.iter()) {
            match &r.matrix {
                None => {}
                Some(Matrix::Diagonal(j)) => out[(*j, *j)] += C64::new(*yi, 0.0),
                Some(Matrix::RankOne(w, a)) => out.ger(C64::new(w * yi, 0.0), a, &a.conjugate(), C64::new(1.0, 0.0)),
            }
        }
        out
    }

    /// G x (rows) and Gᵀ y (scalars).
    fn scalar_apply(&self, x: &DVector<f64>) -> DVector<f64> {
        DVector::from_iterator(self.m(), self.rows.iter().map(|r| r.scalars.iter().map(|&(k, g)| g * x[k]).sum()))
    }

    fn scalar_adjoint(&self, y: &DVector<f64>) -> DVector<f64> {
        let mut out = DVector::zeros(self.scalars);
        for (r, yi) in self.rows.iter().zip(y.iter()) {
            for &(k, g) in &r.scalars {
                out[k] += g * yi;
            }
        }
        out
    }

    /// The Schur complement M_ij = ⟨A_i, X A_j Z⁻¹⟩ + Σ_k g_ik g_jk x_k/z_k, from the
    /// structure: Re(X_pq Z⁻¹_qp), Re((Xa)_p conj(Z⁻¹a)_p) and Re((bᴴXa)(aᴴZ⁻¹b)).
    fn schur(&self, x: &DMatrix<C64>, zinv: &DMatrix<C64>, ratio: &DVector<f64>) -> DMatrix<f64> {
        let m = self.m();
        // Per rank-one row: X a and Z⁻¹ a.
        let images: Vec<Option<(DVector<C64>, DVector<C64>)>> = self
            .rows
            .iter()
            .map(|r| match &r.matrix {
                Some(Matrix::RankOne(_, a)) => Some((x * a, zinv * a)),
                _ => None,
            })
            .collect();
        let mut out = DMatrix::zeros(m, m);
        for i in 0..m {
            for j in 0..=i {
                let sdp = match (&self.rows[i].matrix, &self.rows[j].matrix) {
                    (None, _) | (_, None) => 0.0,
                    (Some(Matrix::Diagonal(p)), Some(Matrix::Diagonal(q))) => (x[(*p, *q)] * zinv[(*q, *p)]).re,
                    (Some(Matrix::Diagonal(p)), Some(Matrix::RankOne(w, _)))
                    | (Some(Matrix::RankOne(w, _)), Some(Matrix::Diagonal(p))) => {
                        let k = if matches!(self.rows[i].matrix, Some(Matrix::RankOne(..))) { i } else { j };
                        let (xa, za) = images[k].as_ref().expect("a rank-one row's images");
                        w * (xa[*p] * za[*p].conj()).re
                    }
                    (Some(Matrix::RankOne(wi, b)), Some(Matrix::RankOne(wj, _))) => {
                        let (xa, za) = images[j].as_ref().expect("a rank-one row's images");
                        wi * wj * (b.dotc(xa) * za.dotc(b)).re
                    }
                };
                let lp: f64 = self.rows[i]
                    .scalars
                    .iter()
                    .map(|&(k, gi)| {
                        self.rows[j]
                            .scalars
                            .iter()
                            .filter(|(l, _)| *l == k)
                            .map(|&(_, gj)| gi * gj * ratio[k])
                            .sum::<f64>()
                    })
                    .sum();
                out[(i, j)] = sdp + lp;
                out[(j, i)] = sdp + lp;
            }
        }
        out
    }

    /// Solves the program (module doc).
    pub fn solve(&self, limits: &Limits) -> Result<Solution, NotConverged> {
        let (n, p, m) = (self.n, self.scalars, self.m());
        let b = DVector::from_iterator(m, self.rows.iter().map(|r| r.rhs));
        let c = DVector::from_column_slice(&self.scalar_objective);
        let cmat = &self.objective;
        let norm = |a: &Option<Matrix>| match a {
            None => 0.0,
            Some(Matrix::Diagonal(_)) => 1.0,
            Some(Matrix::RankOne(w, a)) => w.abs() * a.norm_squared(),
        };
        let row_norm = |r: &Row| (norm(&r.matrix).powi(2) + r.scalars.iter().map(|(_, g)| g * g).sum::<f64>()).sqrt();
        // SDPT3's starting point: X = ξI, Z = ηI, x = ξ, z = η, y = 0.
        let rootn = ((n + p) as f64).sqrt();
        let xi = self
            .rows
            .iter()
            .map(|r| rootn * (1.0 + r.rhs.abs()) / (1.0 + row_norm(r)))
            .fold(10.0_f64.max(rootn), f64::max);
        let eta = self.rows.iter().map(row_norm).fold(10.0_f64.max(rootn).max(cmat.norm()).max(c.norm()), f64::max);
        let mut x = DMatrix::from_diagonal_element(n, n, C64::new(xi, 0.0));
        let mut z = DMatrix::from_diagonal_element(n, n, C64::new(eta, 0.0));
        let mut xs = DVector::from_element(p, xi);
        let mut zs = DVector::from_element(p, eta);
        let mut y = DVector::zeros(m);
        let (b_scale, c_scale) = (1.0 + b.norm(), 1.0 + cmat.norm() + c.norm());
        let order = (n + p) as f64;
        // The worst relative measure so far and when it last fell by a tenth: a solve whose
        // measures stall (rounding, near the optimum of a degenerate program) stops.
        let (mut best, mut improved) = (f64::INFINITY, 0);
        let mut kept: Option<(f64, Solution)> = None;
        for iteration in 0..=limits.max_iterations {
            // Residuals: r_p = b − 𝒜X − Gx, R_d = C + Z − 𝒜*y, r_d = c + z − Gᵀy.
            let rp = &b - self.apply(&x) - self.scalar_apply(&xs);
            let rd = cmat + &z - self.adjoint(&y);
            let rds = &c + &zs - self.scalar_adjoint(&y);
            let primal = inner(cmat, &x) + c.dot(&xs);
            let dual = b.dot(&y);
            let gap = (primal - dual).abs().max(inner(&x, &z) + xs.dot(&zs)) / (1.0 + primal.abs() + dual.abs());
            let measures = (rp.norm() / b_scale, (rd.norm_squared() + rds.norm_squared()).sqrt() / c_scale, gap);
            let worst = measures.0.max(measures.1).max(measures.2);
            let done = |almost: bool| Solution {
                x: x.clone(),
                scalars: xs.clone(),
                objective: primal,
                iterations: iteration,
                almost,
            };
            if worst <= limits.tolerance {
                return Ok(done(false));
            }
            if kept.as_ref().is_none_or(|(w, _)| worst < *w) {
                kept = Some((worst, done(true)));
            }
            let fail = |why: &'static str| match &kept {
                Some((w, s)) if *w <= limits.reduced => Ok(Solution { iterations: iteration, ..s.clone() }),
                _ => Err(NotConverged {
                    iterations: iteration,
                    why,
                    primal: measures.0,
                    dual: measures.1,
                    gap: measures.2,
                }),
            };
            if iteration == limits.max_iterations {
                return fail("the iteration limit");
            }
            if worst < 0.9 * best {
                (best, improved) = (worst, iteration);
            } else if iteration >= improved + STALL {
                return fail("a stall");
            }
            let Some(zchol) = Cholesky::new(z.clone()) else { return fail("Z lost definiteness") };
            let zinv = zchol.inverse();
            let ratio = xs.component_div(&zs);
            let Some(schur) = Cholesky::new(self.schur(&x, &zinv, &ratio)) else {
                return fail("a singular Schur complement");
            };
            let mu = (inner(&x, &z) + xs.dot(&zs)) / order;
            // One Newton direction for the complementarity targets Rc (matrix) and rc (scalars).
            let direction = |rc_mat: &DMatrix<C64>, rc: &DVector<f64>| {
                let rhs = self.apply(&((rc_mat + &x * &rd) * &zinv))
                    + self.scalar_apply(&(rc + xs.component_mul(&rds)).component_div(&zs))
                    - &rp;
                let dy = schur.solve(&rhs);
                let dz = self.adjoint(&dy) - &rd;
                let dx = hermitian_part(&((rc_mat - &x * &dz) * &zinv));
                let dzs = self.scalar_adjoint(&dy) - &rds;
                let dxs = (rc - xs.component_mul(&dzs)).component_div(&zs);
                (dx, dxs, dy, dz, dzs)
            };
            let xz = &x * &z;
            let (dx_a, dxs_a, _, dz_a, dzs_a) = direction(&(-&xz), &(-xs.component_mul(&zs)));
            let Some(ap) = max_step(&x, &dx_a, &xs, &dxs_a) else { return fail("X lost definiteness") };
            let Some(ad) = max_step(&z, &dz_a, &zs, &dzs_a) else { return fail("Z lost definiteness") };
            let (ap, ad) = (ap.min(1.0), ad.min(1.0));
            let mu_aff = (inner(&(&x + &dx_a * C64::new(ap, 0.0)), &(&z + &dz_a * C64::new(ad, 0.0)))
                + (&xs + &dxs_a * ap).dot(&(&zs + &dzs_a * ad)))
                / order;
            let sigma = (mu_aff / mu).clamp(0.0, 1.0).powf((3.0 * ap.min(ad).powi(2)).max(1.0));
            let target = DMatrix::from_diagonal_element(n, n, C64::new(sigma * mu, 0.0)) - &xz - &dx_a * &dz_a;
            let target_s = DVector::from_element(p, sigma * mu) - xs.component_mul(&zs) - dxs_a.component_mul(&dzs_a);
            let (dx, dxs, dy, dz, dzs) = direction(&target, &target_s);
            let Some(ap_max) = max_step(&x, &dx, &xs, &dxs) else { return fail("X lost definiteness") };
            let Some(ad_max) = max_step(&z, &dz, &zs, &dzs) else { return fail("Z lost definiteness") };
            // SDPT3's step: a fraction of the way to the boundary that grows as steps do.
            let gamma = 0.9 + 0.09 * ap.min(ad);
            let (ap, ad) = ((gamma * ap_max).min(1.0), (gamma * ad_max).min(1.0));
            x = hermitian_part(&(&x + &dx * C64::new(ap, 0.0)));
            xs += &dxs * ap;
            y += &dy * ad;
            z = hermitian_part(&(&z + &dz * C64::new(ad, 0.0)));
            zs += &dzs * ad;
        }
        unreachable!("the iteration at max_iterations returns")
    }
}

/// The largest α with X + α dX ⪰ 0 and x + α dx ≥ 0 (∞ if every α is), or None if X is not
/// positive definite.
fn max_step(x: &DMatrix<C64>, dx: &DMatrix<C64>, xs: &DVector<f64>, dxs: &DVector<f64>) -> Option<f64> {
    let chol = Cholesky::new(x.clone())?;
    let l = chol.l();
    // L⁻¹ dX L⁻ᴴ, Hermitian: its smallest eigenvalue λ gives α = −1/λ when negative.
    let half = l.solve_lower_triangular(dx)?;
    let whole = l.solve_lower_triangular(&half.adjoint())?;
    let lowest = hermitian_part(&whole).symmetric_eigenvalues().iter().copied().fold(f64::INFINITY, f64::min);
    let mut alpha = if lowest < 0.0 { -1.0 / lowest } else { f64::INFINITY };
    for (v, d) in xs.iter().zip(dxs.iter()) {
        if *d < 0.0 {
            alpha = alpha.min(-v / d);
        }
    }
    Some(alpha)
}
