//! A small builder over clarabel: variables, affine expressions and cone constraints, so that
//! each subproblem reads like its equations. It knows nothing of UAVs.
//!
//! clarabel solves min ½xᵀPx + qᵀx s.t. Ax + s = b, s ∈ K; a constraint "e ∈ K" with
//! e = c + aᵀx becomes the rows (−aᵀ, c).

use std::ops::{Add, Mul, Neg, Sub};
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// A decision variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Var(usize);

/// c + Σ aᵢ xᵢ.
#[derive(Debug, Clone, Default)]
pub struct Affine {
    terms: Vec<(usize, f64)>,
    constant: f64,
}

impl Affine {
    pub fn constant(c: f64) -> Affine {
        Affine { terms: Vec::new(), constant: c }
    }

    /// Σ coefᵢ·varᵢ.
    pub fn sum<I: IntoIterator<Item = (Var, f64)>>(items: I) -> Affine {
        Affine { terms: items.into_iter().map(|(v, c)| (v.0, c)).collect(), constant: 0.0 }
    }

    /// Value at a solution.
    pub fn value(&self, x: &[f64]) -> f64 {
        self.constant + self.terms.iter().map(|&(i, c)| c * x[i]).sum::<f64>()
    }
}

impl From<Var> for Affine {
    fn from(v: Var) -> Affine {
        Affine { terms: vec![(v.0, 1.0)], constant: 0.0 }
    }
}

impl From<f64> for Affine {
    fn from(c: f64) -> Affine {
        Affine::constant(c)
    }
}

impl<T: Into<Affine>> Add<T> for Affine {
    type Output = Affine;
    fn add(mut self, rhs: T) -> Affine {
        let rhs = rhs.into();
        self.terms.extend(rhs.terms);
        self.constant += rhs.constant;
        self
    }
}

impl<T: Into<Affine>> Sub<T> for Affine {
    type Output = Affine;
    fn sub(self, rhs: T) -> Affine {
        self + (-rhs.into())
    }
}

impl Neg for Affine {
    type Output = Affine;
    fn neg(self) -> Affine {
        self * -1.0
    }
}

impl Mul<f64> for Affine {
    type Output = Affine;
    fn mul(mut self, k: f64) -> Affine {
        for t in &mut self.terms {
            t.1 *= k;
        }
        self.constant *= k;
        self
    }
}

impl<T: Into<Affine>> Add<T> for Var {
    type Output = Affine;
    fn add(self, rhs: T) -> Affine {
        Affine::from(self) + rhs
    }
}

impl<T: Into<Affine>> Sub<T> for Var {
    type Output = Affine;
    fn sub(self, rhs: T) -> Affine {
        Affine::from(self) - rhs
    }
}

impl Mul<f64> for Var {
    type Output = Affine;
    fn mul(self, k: f64) -> Affine {
        Affine { terms: vec![(self.0, k)], constant: 0.0 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Cone {
    SecondOrder(usize),
    Exponential,
    Power(f64),
    /// An n×n symmetric matrix ⪰ 0, as its scaled upper triangle (needs the `sdr` feature).
    #[cfg_attr(not(feature = "sdr"), allow(dead_code))]
    Psd(usize),
}

/// A conic program under construction. Equalities and inequalities are gathered into one
/// zero cone and one nonnegative cone at solve time; the other cones keep their order.
#[derive(Debug)]
pub struct Program {
    n: usize,
    objective: Vec<(usize, f64)>,
    /// clarabel minimises the objective times this (see [`Program::maximize_scaled`]).
    objective_scale: f64,
    zeros: Vec<Affine>,
    nonnegatives: Vec<Affine>,
    rows: Vec<Affine>,
    cones: Vec<Cone>,
}

impl Program {
    /// Whether the program holds a PSD cone (the SDR's dense programs).
    fn has_psd(&self) -> bool {
        self.cones.iter().any(|c| matches!(c, Cone::Psd(_)))
    }
}

/// Why a conic solve did not give a usable point.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ConicError {
    #[error("clarabel could not set up the problem: {0}")]
    Setup(String),
    /// The solve ran and failed; what it cost still counts.
    #[error("clarabel ended with status {status}")]
    Status { status: String, stats: SolveStats },
}

/// clarabel's iteration cap and tolerances for one solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub max_iter: u32,
    pub tol_feas: f64,
    /// Absolute and relative duality gap (either ends a solve).
    pub tol_gap: f64,
    pub tol_gap_rel: f64,
}

impl ConicError {
    /// What the failed solve cost (nothing for a setup error).
    pub fn stats(&self) -> SolveStats {
        match self {
            ConicError::Status { stats, .. } => *stats,
            ConicError::Setup(_) => SolveStats::default(),
        }
    }
}

/// A solved program.
#[derive(Debug, Clone)]
pub struct Solution {
    pub x: Vec<f64>,
    pub stats: SolveStats,
}

/// What one solve cost (for benchmarks and the history), and how it ended.
#[derive(Debug, Clone, Copy, Default)]
pub struct SolveStats {
    pub variables: usize,
    pub rows: usize,
    pub cones: usize,
    pub iterations: u32,
    /// clarabel's own time (setup and solve), and the wall time of assembly plus solve.
    pub solver_s: f64,
    pub wall_s: f64,
    /// Whether clarabel reached only its reduced accuracy.
    pub almost: bool,
    /// The maximised objective's value (without the ignored constant); NaN for a failed solve.
    pub objective: f64,
}

impl SolveStats {
    /// These solves and then `next`'s (one step solved more than once): the sizes and the
    /// objective are the last program's, the iterations and times add up.
    pub fn and(&self, next: &SolveStats) -> SolveStats {
        SolveStats {
            iterations: self.iterations + next.iterations,
            solver_s: self.solver_s + next.solver_s,
            wall_s: self.wall_s + next.wall_s,
            almost: self.almost || next.almost,
            ..*next
        }
    }
}

impl Solution {
    pub fn stats(&self) -> SolveStats {
        self.stats
    }

    pub fn get(&self, v: Var) -> f64 {
        self.x[v.0]
    }

    pub fn eval(&self, e: &Affine) -> f64 {
        e.value(&self.x)
    }
}

impl Default for Program {
    fn default() -> Program {
        Program::new()
    }
}

impl Program {
    pub fn new() -> Program {
        Program {
            n: 0,
            objective: Vec::new(),
            objective_scale: 1.0,
            zeros: Vec::new(),
            nonnegatives: Vec::new(),
            rows: Vec::new(),
            cones: Vec::new(),
        }
    }

    pub fn var(&mut self) -> Var {
        self.n += 1;
        Var(self.n - 1)
    }

    pub fn vars(&mut self, count: usize) -> Vec<Var> {
        (0..count).map(|_| self.var()).collect()
    }

    pub fn variables(&self) -> usize {
        self.n
    }

    /// Maximise a linear objective (the constant is ignored).
    pub fn maximize(&mut self, e: Affine) {
        self.maximize_scaled(e, 1.0);
    }

    /// Maximise `e`, handed to clarabel times `scale` (> 0): clarabel's relative gap is
    /// absolute below 1, so an objective scaled to about 1 has the same relative accuracy on
    /// every scene. The solution and the reported objective are `e`'s.
    pub fn maximize_scaled(&mut self, e: Affine, scale: f64) {
        self.objective = e.terms.into_iter().map(|(i, c)| (i, -c * scale)).collect();
        self.objective_scale = scale;
    }

    /// e = 0.
    pub fn eq(&mut self, e: Affine) {
        self.zeros.push(e);
    }

    /// e ≥ 0.
    pub fn nonneg(&mut self, e: Affine) {
        self.nonnegatives.push(e);
    }

    /// a ≤ b.
    pub fn le(&mut self, a: impl Into<Affine>, b: impl Into<Affine>) {
        self.nonneg(b.into() - a.into());
    }

    /// ‖xs‖ ≤ t.
    pub fn soc(&mut self, t: impl Into<Affine>, xs: Vec<Affine>) {
        self.cones.push(Cone::SecondOrder(1 + xs.len()));
        self.rows.push(t.into());
        self.rows.extend(xs);
    }

    /// ‖xs‖² ≤ u·w with u, w ≥ 0, as ‖(2xs, u − w)‖ ≤ u + w.
    pub fn rotated_soc(&mut self, u: impl Into<Affine>, w: impl Into<Affine>, xs: Vec<Affine>) {
        let (u, w) = (u.into(), w.into());
        let mut rest: Vec<Affine> = xs.into_iter().map(|x| x * 2.0).collect();
        rest.push(u.clone() - w.clone());
        self.soc(u + w, rest);
    }

    /// y·exp(x/y) ≤ z (clarabel's exponential cone).
    pub fn exp_cone(&mut self, x: impl Into<Affine>, y: impl Into<Affine>, z: impl Into<Affine>) {
        self.cones.push(Cone::Exponential);
        self.rows.extend([x.into(), y.into(), z.into()]);
    }

    /// x^α y^(1−α) ≥ |z| with x, y ≥ 0 (clarabel's power cone).
    pub fn pow_cone(&mut self, x: impl Into<Affine>, y: impl Into<Affine>, z: impl Into<Affine>, alpha: f64) {
        self.cones.push(Cone::Power(alpha));
        self.rows.extend([x.into(), y.into(), z.into()]);
    }

    /// The symmetric n×n matrix of entries `entry(row, col)` is PSD. clarabel's triangle
    /// form: the upper triangle column by column, off-diagonal entries times √2.
    #[cfg(feature = "sdr")]
    pub fn psd(&mut self, n: usize, entry: impl Fn(usize, usize) -> Affine) {
        self.cones.push(Cone::Psd(n));
        for col in 0..n {
            for row in 0..=col {
                let e = entry(row, col);
                self.rows.push(if row == col { e } else { e * std::f64::consts::SQRT_2 });
            }
        }
    }

    /// r ≤ ln(e), through the exponential cone: exp(r) ≤ e.
    pub fn log_le(&mut self, r: impl Into<Affine>, e: impl Into<Affine>) {
        self.exp_cone(r, 1.0, e);
    }

    /// Solves with clarabel, within `limits`.
    pub fn solve(&self, limits: &Limits) -> Result<Solution, ConicError> {
        let start = Instant::now();
        let all = self.zeros.iter().chain(&self.nonnegatives).chain(&self.rows);
        let m = self.zeros.len() + self.nonnegatives.len() + self.rows.len();
        let (mut ii, mut jj, mut vv) = (Vec::new(), Vec::new(), Vec::new());
        let mut b = Vec::with_capacity(m);
        for (r, row) in all.enumerate() {
            for &(j, c) in &row.terms {
                if c != 0.0 {
                    ii.push(r);
                    jj.push(j);
                    vv.push(-c);
                }
            }
            b.push(row.constant);
        }
        let a = CscMatrix::new_from_triplets(m, self.n, ii, jj, vv);
        let p = CscMatrix::zeros((self.n, self.n));
        let mut q = vec![0.0; self.n];
        for &(i, c) in &self.objective {
            q[i] += c;
        }
        let mut cones: Vec<SupportedConeT<f64>> = Vec::with_capacity(self.cones.len() + 2);
        if !self.zeros.is_empty() {
            cones.push(SupportedConeT::ZeroConeT(self.zeros.len()));
        }
        if !self.nonnegatives.is_empty() {
            cones.push(SupportedConeT::NonnegativeConeT(self.nonnegatives.len()));
        }
        cones.extend(self.cones.iter().map(|c| match *c {
            Cone::SecondOrder(n) => SupportedConeT::SecondOrderConeT(n),
            Cone::Exponential => SupportedConeT::ExponentialConeT(),
            Cone::Power(a) => SupportedConeT::PowerConeT(a),
            #[cfg(feature = "sdr")]
            Cone::Psd(n) => SupportedConeT::PSDTriangleConeT(n),
            #[cfg(not(feature = "sdr"))]
            Cone::Psd(_) => unreachable!("PSD cones are only built with the `sdr` feature"),
        }));
        let has_psd = self.has_psd();
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(limits.max_iter)
            .tol_feas(limits.tol_feas)
            .tol_gap_abs(limits.tol_gap)
            .tol_gap_rel(limits.tol_gap_rel)
            // clarabel's LDL: faer's supernodal one for the dense KKT systems of PSD cones,
            // QDLDL for everything else (its default without faer: those solve as before).
            .direct_solve_method(if has_psd { "faer" } else { "qdldl" }.into())
            .build()
            .map_err(|e| ConicError::Setup(format!("{e:?}")))?;
        let setup = Instant::now();
        let mut solver =
            DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|e| ConicError::Setup(format!("{e:?}")))?;
        // clarabel's setup (equilibration, ordering, symbolic factorisation) is its own work
        // too: it counts with the solve.
        let setup_s = setup.elapsed().as_secs_f64();
        solver.solve();
        let status = solver.solution.status;
        let mut stats = SolveStats {
            variables: self.n,
            rows: m,
            cones: cones.len(),
            iterations: solver.solution.iterations,
            solver_s: setup_s + solver.solution.solve_time,
            wall_s: start.elapsed().as_secs_f64(),
            almost: false,
            objective: f64::NAN,
        };
        // Short of full accuracy, a point is still usable when it is nearly primal feasible:
        // every caller re-checks its proposal with the true formulas before keeping it.
        stats.almost = match status {
            SolverStatus::Solved => false,
            SolverStatus::AlmostSolved => true,
            SolverStatus::InsufficientProgress | SolverStatus::MaxIterations | SolverStatus::MaxTime
                if solver.solution.r_prim < 1e-6 =>
            {
                true
            }
            // The dense PSD programs of the SDR can end in a numerical error next to the
            // optimum; their candidates are checked with the true formulas like any other.
            SolverStatus::NumericalError if has_psd && solver.solution.r_prim < 1e-6 => true,
            other => {
                return Err(ConicError::Status {
                    status: format!("{other:?} (primal residual {:.1e})", solver.solution.r_prim),
                    stats,
                })
            }
        };
        stats.objective = -solver.solution.obj_val / self.objective_scale;
        Ok(Solution { x: solver.solution.x.clone(), stats })
    }
}
