//! Sub-problem III by semidefinite relaxation (the paper's P3.2.1) and the rank-penalty SCA of
//! its Algorithm 1, slot by slot, on clarabel's PSD cone.
//!
//! With u_l = e^{jφ_l}, the array gain toward a UE is |cᵀu|² with c_l = e^{j(β_l − θ_l)}, i.e.
//! tr(A W) with A = c̄cᵀ and W = uuᴴ. The complex Hermitian W = R + jS (R symmetric, S
//! antisymmetric) is carried as its real symmetric embedding X = [[R, −S], [S, R]], and
//! X ⪰ 0 ⇔ W ⪰ 0; tr(AW) = Σ_ij Re(A_ij) R_ij + Im(A_ij) S_ij is linear in (R, S).
//!
//! What is maximised per slot, with Bob k and the Willies m ≠ k:
//! - under the L² bound (C7~) the leakage does not enter covertness, so Bob's gain tr(A_k W)
//!   with diag(W) = 1 and W ⪰ 0; every Willie's leakage is kept at most the aligned phases'.
//! - with the exact leakage, the covert cap is ε g_jm/(tr(B_m W)|h̃_arm|²) and, jamming-
//!   limited, Bob's covert SINR grows with tr(A_k W)·cap: the ratio of Bob's gain to the
//!   largest weighted leakage. Charnes–Cooper makes it an SDP in W̃ = tW: maximise tr(A_k W̃)
//!   s.t. ŵ_m tr(B_m W̃) ≤ 1, tr(B_m W̃) ≤ t·ℓ_m (the aligned phases' leakage), diag(W̃) = t.
//!   The weights ŵ_m are scaled so that the aligned phases sit at t = 1, and t ≤ p_a^max/p_a:
//!   beyond that p_a is at its maximum and a lower leakage gains nothing (without the cap the
//!   ratio is unbounded wherever the relaxation can null every Willie). Where the planner
//!   judges covertness over a margin (the slot's reach), a Willie's leakage is its worst case
//!   (√x + s)², s the margin's spread, and the SDR takes its tangent at the aligned phases'
//!   ℓ_m, a + b·… ≥ (√x + s)² (concave in x, so restrictive and tight there): the rows become
//!   ŵ_m(a_m tr(B_m W̃) + b_m t) ≤ 1, and the gains in ŵ_m their worst cases too.
//!
//! Rank one (Lemma 1): W is rank one iff the L − 1 smallest eigenvalues vanish, i.e. iff
//! Vᴴ W V = 0 for V their eigenvectors. Algorithm 1 penalises ψ ≥ that part with a weight μ
//! that grows by ϱ per step, V taken from the previous step. Here ψ ≥ tr(Vᴴ W̃ V) = tr W̃ −
//! v_Lᴴ W̃ v_L: it vanishes exactly when ψI − VᴴW̃V ⪰ 0 does with ψ = 0 (VᴴW̃V ⪰ 0), as one
//! linear row instead of an (L−1)² LMI whose coefficients alone are O(L⁴). The steps stop when
//! λ_{L−1}/λ_L is below `beam_rank_tolerance`; the phases are those of the top eigenvector,
//! or, if the gap stays open, the best of `beam_randomisations` Gaussian draws ξ ~ CN(0, W);
//! a slot keeps the aligned phases when neither does better on its objective.

use nalgebra::{Complex, DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::{beam, power, Block};
use crate::conic::{Affine, Program, Solution, SolveStats, Var};
use crate::model::irs::Irs;
use crate::plan::{BeamSlot, BlockKind, Extraction, Slot, Termination};
use crate::planner::covert_cap::judged_gains;
use crate::planner::error::PlanError;
use crate::planner::penalty::{self, Flow, Penalty};
use crate::planner::sca::Outcome;
use crate::scene::Scene;
use crate::sdp;
use crate::settings::{Covertness, SolverSettings};

/// c_l = e^{j(β_l − θ_l)} = conj(e_k,l)·e_a,l ([`crate::model::irs::Irs::coefficients`]) at
/// the slot's UIRS place toward `q`: the array gain is |cᵀu|², u_l = r(φ_l), the surface's
/// reflection ([`crate::model::irs::Irs::array_factor`]).
pub fn gain_vector(scene: &Scene, q_r: &nalgebra::Vector3<f64>, q: &nalgebra::Vector3<f64>) -> Vec<Complex<f64>> {
    scene.irs.coefficients(&scene.ap, q_r, q, scene.radio.propagation.wavelength_m)
}

/// Eigenvalues (ascending) and eigenvectors of a Hermitian matrix.
pub fn eigen(w: &DMatrix<Complex<f64>>) -> (Vec<f64>, DMatrix<Complex<f64>>) {
    let e = nalgebra::SymmetricEigen::new(w.clone());
    let mut order: Vec<usize> = (0..w.nrows()).collect();
    order.sort_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]));
    let values = order.iter().map(|&i| e.eigenvalues[i]).collect();
    let vectors = DMatrix::from_fn(w.nrows(), w.nrows(), |r, c| e.eigenvectors[(r, order[c])]);
    (values, vectors)
}

/// Lemma 1's rank-one gap λ_{L−1}/λ_L (eigenvalues clipped at 0): 0 iff W is rank one.
pub fn rank_one_gap(w: &DMatrix<Complex<f64>>) -> f64 {
    let (values, _) = eigen(w);
    let n = values.len();
    if n < 2 {
        return 0.0;
    }
    let top = values[n - 1].max(0.0);
    if top <= 0.0 {
        return f64::INFINITY;
    }
    values[n - 2].max(0.0) / top
}

/// The Hermitian matrix variable of one slot: R (upper triangle with the diagonal) and the
/// strict upper triangle of S.
struct HermitianVar {
    l: usize,
    r: Vec<Var>,
    s: Vec<Var>,
}

impl HermitianVar {
    fn new(prog: &mut Program, l: usize) -> HermitianVar {
        HermitianVar { l, r: prog.vars(l * (l + 1) / 2), s: prog.vars(l * (l - 1) / 2) }
    }

    fn tri(i: usize, j: usize) -> usize {
        // Column-major upper triangle, i ≤ j.
        j * (j + 1) / 2 + i
    }

    fn strict(i: usize, j: usize) -> usize {
        // Column-major strict upper triangle, i < j.
        j * (j - 1) / 2 + i
    }

    fn re(&self, i: usize, j: usize) -> Affine {
        let (a, b) = if i <= j { (i, j) } else { (j, i) };
        self.r[Self::tri(a, b)].into()
    }

    fn im(&self, i: usize, j: usize) -> Affine {
        match i.cmp(&j) {
            std::cmp::Ordering::Less => self.s[Self::strict(i, j)].into(),
            std::cmp::Ordering::Greater => Affine::from(self.s[Self::strict(j, i)]) * -1.0,
            std::cmp::Ordering::Equal => Affine::constant(0.0),
        }
    }

    /// tr(c̄cᵀ W) = |cᵀu|² for W = uuᴴ, as an affine expression.
    fn quad(&self, c: &[Complex<f64>]) -> Affine {
        let mut terms: Vec<(Var, f64)> = Vec::with_capacity(self.l * self.l);
        for j in 0..self.l {
            for i in 0..=j {
                let a = c[i].conj() * c[j];
                if i == j {
                    terms.push((self.r[Self::tri(i, i)], a.re));
                } else {
                    terms.push((self.r[Self::tri(i, j)], 2.0 * a.re));
                    terms.push((self.s[Self::strict(i, j)], 2.0 * a.im));
                }
            }
        }
        Affine::sum(terms)
    }

    /// X = [[R, −S], [S, R]] ⪰ 0.
    fn psd(&self, prog: &mut Program) {
        let l = self.l;
        let entry = |row: usize, col: usize| -> Affine {
            let (i, j) = (row % l, col % l);
            match (row < l, col < l) {
                (true, true) | (false, false) => self.re(i, j),
                (true, false) => self.im(i, j) * -1.0,
                (false, true) => self.im(i, j),
            }
        };
        prog.psd(2 * l, entry);
    }

    fn value(&self, x: &Solution) -> DMatrix<Complex<f64>> {
        DMatrix::from_fn(self.l, self.l, |i, j| Complex::new(x.eval(&self.re(i, j)), x.eval(&self.im(i, j))))
    }
}

/// How far a candidate's leakage toward a Willie may pass the aligned phases' (relative): the
/// relaxation holds its rows to clarabel's 10⁻⁶, so its extracted phases may too; the power
/// block that follows takes every leakage as it is.
const LEAK_TOLERANCE: f64 = 1e-6;

/// The Hermitian solver's stopping rule: ten times tighter than clarabel's 10⁻⁶, as it costs
/// little (in double precision these programs stall near a relative gap of 10⁻⁸). A solve
/// that stalls short of it (ill-conditioned as W̃ nears rank one: about one slot in a few
/// hundred) keeps its best iterate, flagged inexact, if that is within 10⁻⁵, stricter than
/// clarabel's own reduced accuracy (10⁻⁴ on the residuals, 5·10⁻⁵ on the gap); every
/// extracted phase is checked against the exact leakage anyway. Short of that, clarabel.
pub const HERMITIAN_LIMITS: sdp::Limits = sdp::Limits { tolerance: 1e-7, reduced: 1e-5, max_iterations: 100 };

/// One slot's problem: Bob's and the Willies' gain vectors and the slot's objective.
pub struct SlotObjective {
    /// The surface: its array factor for a candidate's phases.
    irs: Irs,
    /// The phases aligned to Bob: the reference every candidate must not out-leak.
    aligned: Vec<f64>,
    bob: Vec<Complex<f64>>,
    /// Per Willie: its gain vector, the aligned phases' leakage ℓ_m and the weight ŵ_m
    /// (exact covertness only).
    willies: Vec<(Vec<Complex<f64>>, f64, f64)>,
    /// Per Willie, the planner's worst case over its margin of a nominal leakage x, as the
    /// tangent at ℓ of (√x + s)² (s the margin's spread, [`crate::links::Worst`]): slope and
    /// offset of a restrictive affine bound, tight at the aligned phases (1 and 0 without a
    /// margin).
    worst: Vec<(f64, f64)>,
    exact: bool,
    /// The most the covert cap may usefully grow: until p_a reaches p_a^max at the slot's
    /// p̂_j. Without it the ratio is unbounded wherever the relaxation can null every Willie.
    t_max: f64,
}

impl SlotObjective {
    /// Slot `n` of `slots` (its neighbours give its path, over which covertness is judged).
    pub fn new(scene: &Scene, solver: &SolverSettings, slots: &[Slot], n: usize) -> SlotObjective {
        let s = &slots[n];
        let q_r = s.q_r();
        let aligned_phases =
            scene.irs.aligned_phases(&scene.ap, &q_r, &scene.ues[s.ue], scene.radio.propagation.wavelength_m);
        let aligned = &aligned_phases[..];
        let bob = gain_vector(scene, &q_r, &scene.ues[s.ue]);
        let gains = judged_gains(scene, solver, slots, n, aligned);
        let others: Vec<usize> = scene.willies(s.ue).collect();
        let tiny = 1e-12 * scene.irs.aligned_gain();
        let worst_terms: Vec<(f64, f64)> = others
            .iter()
            .map(|&m| match &gains.worst {
                Some(w) => {
                    let x0 = gains.array[m].max(tiny);
                    let spread = (w.array[m].sqrt() - gains.array[m].sqrt()).max(0.0);
                    (1.0 + spread / x0.sqrt(), spread * x0.sqrt() + spread * spread)
                }
                None => (1.0, 0.0),
            })
            .collect();
        let mut willies: Vec<(Vec<Complex<f64>>, f64, f64)> = others
            .iter()
            .map(|&m| {
                let c = gain_vector(scene, &q_r, scene.listener(m));
                let leak = scene.irs.array_factor(&c, aligned);
                // 1/cap's factor for Willie m: |h̃_arm|²/(ε g_jm), both at their worst over
                // the margin as the cap takes them.
                let (cascaded, jam) = gains.willie_gains(m);
                (c, leak, cascaded / (scene.epsilon * jam))
            })
            .collect();
        // Scale the weights so that the aligned phases have max_m ŵ_m A_m(ℓ_m) = 1.
        let worst =
            willies.iter().zip(&worst_terms).map(|((_, leak, w), (a, b))| w * (a * leak + b)).fold(0.0, f64::max);
        if worst > 0.0 {
            for x in &mut willies {
                x.2 /= worst;
            }
        }
        let t_max = (scene.power.p_a_max_w / s.p_a.max(f64::MIN_POSITIVE)).max(1.0);
        SlotObjective {
            irs: scene.irs,
            aligned: aligned_phases,
            bob,
            willies,
            worst: worst_terms,
            exact: solver.covertness == Covertness::Exact,
            t_max,
        }
    }

    /// The slot's objective for phases: Bob's gain, or (exact) its ratio to the largest
    /// weighted leakage; None where a leakage exceeds the aligned phases'.
    pub fn value(&self, phases: &[f64]) -> Option<f64> {
        let bob = self.irs.array_factor(&self.bob, phases);
        let mut worst: f64 = 0.0;
        for ((c, leak, w), (a, b)) in self.willies.iter().zip(&self.worst) {
            let l = self.irs.array_factor(c, phases);
            if l > leak * (1.0 + LEAK_TOLERANCE) + 1e-12 {
                return None;
            }
            worst = worst.max(w * (a * l + b));
        }
        Some(self.ratio(bob, worst))
    }

    /// Bob's gain per unit of the largest weighted leakage, the leakage counted no lower
    /// than 1/t_max (below that p_a is at p_a^max and a lower leakage gains nothing).
    fn ratio(&self, bob: f64, worst: f64) -> f64 {
        if self.exact {
            bob / worst.max(1.0 / self.t_max)
        } else {
            bob
        }
    }

    /// The objective of a relaxed (not necessarily rank-one) W with diag(W) = 1.
    fn relaxed(&self, w: &DMatrix<Complex<f64>>) -> f64 {
        let bob = trace_gain(&self.bob, w);
        let worst = self
            .willies
            .iter()
            .zip(&self.worst)
            .map(|((c, _, weight), (a, b))| weight * (a * trace_gain(c, w) + b))
            .fold(0.0, f64::max);
        self.ratio(bob, worst)
    }

    /// The relaxation, with the rank penalty μ·(tr W̃ − v_topᴴ W̃ v_top) where a top
    /// eigenvector is given: the Hermitian W (W̃/t with the exact leakage) and the solve's
    /// cost, from the interior-point method of [`crate::sdp`] on the complex L×L form; where
    /// that does not converge, from clarabel ([`SlotObjective::relax_clarabel`]).
    pub fn relax(
        &self,
        solver: &SolverSettings,
        penalty: Option<(f64, &DVector<Complex<f64>>)>,
    ) -> Result<(DMatrix<Complex<f64>>, SolveStats), String> {
        let start = std::time::Instant::now();
        let program = self.hermitian_program(penalty);
        match program.solve(&HERMITIAN_LIMITS) {
            Ok(sol) => {
                let mut w = sol.x;
                if self.exact && sol.scalars[0] > 0.0 {
                    w /= Complex::new(sol.scalars[0], 0.0);
                }
                let elapsed = start.elapsed().as_secs_f64();
                let stats = SolveStats {
                    variables: program.n * program.n + program.scalars,
                    rows: program.rows.len(),
                    cones: 1 + program.scalars,
                    iterations: sol.iterations,
                    solver_s: elapsed,
                    wall_s: elapsed,
                    almost: sol.almost,
                    objective: sol.objective,
                };
                Ok((w, stats))
            }
            Err(_) => self.relax_clarabel(solver, penalty),
        }
    }

    /// The relaxation as a Hermitian SDP: W̃ ⪰ 0 and the scalars x ≥ 0, with the exact
    /// leakage x = (t, t_max − t, then per Willie the slacks of the aligned phases' leakage
    /// and of the weighted worst case); under the bound t = 1 and x the leakage slacks. The
    /// penalty's ψ = tr W̃ − vᴴW̃v with tr W̃ = L·t is folded into the objective.
    fn hermitian_program(&self, penalty: Option<(f64, &DVector<Complex<f64>>)>) -> sdp::Program {
        let l = self.bob.len();
        let willies = self.willies.len();
        let conj = |c: &[Complex<f64>]| DVector::from_iterator(l, c.iter().map(|z| z.conj()));
        // tr(c̄cᵀ W) = aᴴWa with a = c̄. Objectives are of order L²: scaled to O(1).
        let scale = 1.0 / (l * l) as f64;
        let bob = conj(&self.bob);
        let mut objective = &bob * bob.adjoint() * Complex::new(scale, 0.0);
        let mut t_objective = 0.0;
        if let Some((mu, top)) = penalty {
            objective += top * top.adjoint() * Complex::new(mu * scale, 0.0);
            t_objective = -mu * scale * l as f64;
        }
        let (t, cap) = (0, 1);
        let (leak_slack, worst_slack) = if self.exact { (2, 2 + willies) } else { (0, willies) };
        let mut rows: Vec<sdp::Row> = (0..l)
            .map(|i| {
                let (scalars, rhs) = if self.exact { (vec![(t, -1.0)], 0.0) } else { (Vec::new(), 1.0) };
                sdp::Row { matrix: Some(sdp::Matrix::Diagonal(i)), scalars, rhs }
            })
            .collect();
        for (m, ((c, leak, weight), (a, b))) in self.willies.iter().zip(&self.worst).enumerate() {
            let v = conj(c);
            if self.exact {
                rows.push(sdp::Row {
                    matrix: Some(sdp::Matrix::RankOne(1.0, v.clone())),
                    scalars: vec![(t, -leak), (leak_slack + m, 1.0)],
                    rhs: 0.0,
                });
                // ŵ (a·tr(B W̃) + b·t) ≤ 1: the worst case's tangent, homogenised in t.
                rows.push(sdp::Row {
                    matrix: Some(sdp::Matrix::RankOne(weight * a, v)),
                    scalars: vec![(t, weight * b), (worst_slack + m, 1.0)],
                    rhs: 1.0,
                });
            } else {
                rows.push(sdp::Row {
                    matrix: Some(sdp::Matrix::RankOne(1.0, v)),
                    scalars: vec![(leak_slack + m, 1.0)],
                    rhs: *leak,
                });
            }
        }
        let scalars = if self.exact {
            rows.push(sdp::Row { matrix: None, scalars: vec![(t, 1.0), (cap, 1.0)], rhs: self.t_max });
            2 + 2 * willies
        } else {
            willies
        };
        let mut scalar_objective = vec![0.0; scalars];
        if self.exact {
            scalar_objective[t] = t_objective;
        }
        sdp::Program { n: l, scalars, objective, scalar_objective, rows }
    }

    /// The same relaxation on clarabel's PSD cone, the reference for [`Self::relax`]: the rank
    /// penalty as μ·ψ, ψ ≥ tr W̃ − v_topᴴ W̃ v_top, and W as the real PSD matrix
    /// [[R, −S], [S, R]] (its dense cone block makes it far slower than [`Self::relax`]).
    pub fn relax_clarabel(
        &self,
        solver: &SolverSettings,
        penalty: Option<(f64, &DVector<Complex<f64>>)>,
    ) -> Result<(DMatrix<Complex<f64>>, SolveStats), String> {
        let l = self.bob.len();
        let mut prog = Program::new();
        let w = HermitianVar::new(&mut prog, l);
        // t = 1 under the bound; a variable (Charnes–Cooper) with the exact leakage.
        let t: Affine = if self.exact {
            let t = prog.var();
            prog.nonneg(t.into());
            prog.le(t, self.t_max);
            t.into()
        } else {
            Affine::constant(1.0)
        };
        for i in 0..l {
            prog.eq(w.re(i, i) - t.clone());
        }
        for ((c, leak, weight), (a, b)) in self.willies.iter().zip(&self.worst) {
            let q = w.quad(c);
            prog.le(q.clone(), t.clone() * *leak);
            if self.exact {
                // ŵ (a·tr(B W̃) + b·t) ≤ 1: the worst case's tangent, homogenised in t.
                if *b == 0.0 && *a == 1.0 {
                    prog.le(q * *weight, 1.0);
                } else {
                    prog.le((q * *a + t.clone() * *b) * *weight, 1.0);
                }
            }
        }
        w.psd(&mut prog);
        // Objectives are of order L²: scaled to O(1).
        let scale = 1.0 / (l * l) as f64;
        let mut objective = w.quad(&self.bob) * scale;
        if let Some((mu, top)) = penalty {
            let psi = prog.var();
            let conj_top: Vec<Complex<f64>> = top.iter().map(|z| z.conj()).collect();
            let trace = (0..l).fold(Affine::constant(0.0), |acc, i| acc + w.re(i, i));
            prog.le((trace - w.quad(&conj_top)) * scale, psi);
            objective = objective - Affine::from(psi) * mu;
        }
        prog.maximize(objective);
        let sol = prog.solve(&solver.limits()).map_err(|e| e.to_string())?;
        let mut wv = w.value(&sol);
        let t_value = sol.eval(&t);
        if t_value > 0.0 {
            wv /= Complex::new(t_value, 0.0);
        }
        Ok((wv, sol.stats()))
    }
}

/// The largest difference between two phase vectors after their common rotation is taken
/// out, rad: every gain |cᵀu|² is blind to that rotation, and an eigenvector's is arbitrary.
pub fn phase_distance(a: &[f64], b: &[f64]) -> f64 {
    let rotation = a.iter().zip(b).map(|(x, y)| Complex::from_polar(1.0, x - y)).sum::<Complex<f64>>().arg();
    let wrap = |d: f64| (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    a.iter().zip(b).map(|(x, y)| wrap(x - y - rotation).abs()).fold(0.0, f64::max)
}

/// Phases of a complex vector, wrapped to [0, 2π).
fn phases_of(v: impl Iterator<Item = Complex<f64>>) -> Vec<f64> {
    v.map(|z| z.arg().rem_euclid(2.0 * std::f64::consts::PI)).collect()
}

/// A slot's relaxation solver: [`SlotObjective::relax`], or clarabel's reference.
pub type Relax = fn(
    &SlotObjective,
    &SolverSettings,
    Option<(f64, &DVector<Complex<f64>>)>,
) -> Result<(DMatrix<Complex<f64>>, SolveStats), String>;

/// Algorithm 1 for one slot: the SDR, the rank-penalty steps, the extraction.
/// Slot `n` of `slots`.
pub fn slot(
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    n: usize,
    outcome: &mut Outcome,
) -> (Vec<f64>, BeamSlot) {
    slot_with(scene, solver, slots, n, outcome, SlotObjective::relax)
}

/// [`slot`] with the relaxations solved by `relax`.
pub fn slot_with(
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    n: usize,
    outcome: &mut Outcome,
    relax: Relax,
) -> (Vec<f64>, BeamSlot) {
    let problem = SlotObjective::new(scene, solver, slots, n);
    let aligned = problem.aligned.clone();
    let (mut w, stats) = match relax(&problem, solver, None) {
        Ok(x) => x,
        // The relaxation itself failed: the slot keeps the aligned phases, and says so.
        Err(_) => {
            let v = problem.value(&aligned).unwrap_or(0.0);
            let report = BeamSlot {
                slot: n,
                gap: None,
                steps: 0,
                extraction: Extraction::Aligned,
                bob_gain: problem.irs.array_factor(&problem.bob, &aligned),
                sdr_bob_gain: None,
                sdr_objective: None,
                objective: v,
                aligned_objective: v,
            };
            return (aligned, report);
        }
    };
    outcome.count(&stats);
    let sdr_bob_gain = trace_gain(&problem.bob, &w);
    let sdr_objective = problem.relaxed(&w);
    let mut steps = 0;
    let mut gap = rank_one_gap(&w);
    let penalty = Penalty::from_start(solver.sdr.penalty_start, solver.sdr.penalty_growth, solver.sdr.penalty_max);
    // How the steps ended shows in the report's gap and step count.
    let _ = penalty::run(penalty, solver.sdr.max_steps, |_, mu| {
        if gap <= solver.sdr.rank_tolerance {
            return Ok::<_, std::convert::Infallible>(Flow::Stop(Termination::Converged));
        }
        let (_, vectors) = eigen(&w);
        let top = vectors.column(vectors.ncols() - 1).into_owned();
        match relax(&problem, solver, Some((mu, &top))) {
            Ok((next, stats)) => {
                outcome.count(&stats);
                w = next;
            }
            // A penalised step that fails ends the steps at the last solution.
            Err(_) => return Ok(Flow::Stop(Termination::SolverFailure)),
        }
        steps += 1;
        gap = rank_one_gap(&w);
        Ok(Flow::Relaxed)
    });
    let aligned_objective = problem.value(&aligned).unwrap_or(0.0);
    let (values, vectors) = eigen(&w);
    let top = vectors.column(vectors.ncols() - 1);
    let mut best = (aligned.clone(), aligned_objective, Extraction::Aligned);
    let eigen_phases = phases_of(top.iter().copied());
    if let Some(v) = problem.value(&eigen_phases) {
        if v > best.1 {
            best = (eigen_phases, v, Extraction::Eigenvector);
        }
    }
    if gap > solver.sdr.rank_tolerance {
        // ξ = U Λ^{1/2} r, r ~ CN(0, I): a draw with covariance W.
        let mut rng = ChaCha8Rng::seed_from_u64(solver.seed ^ (n as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let l = values.len();
        let scaled = DMatrix::from_fn(l, l, |r, c| vectors[(r, c)] * values[c].max(0.0).sqrt());
        for _ in 0..solver.sdr.randomisations {
            let r = DVector::from_fn(l, |_, _| {
                Complex::new(rng.sample::<f64, _>(StandardNormal), rng.sample::<f64, _>(StandardNormal))
            });
            let xi = &scaled * r;
            let candidate = phases_of(xi.iter().copied());
            if let Some(v) = problem.value(&candidate) {
                if v > best.1 {
                    best = (candidate, v, Extraction::Randomisation);
                }
            }
        }
    }
    let (phases, objective, extraction) = best;
    let report = BeamSlot {
        slot: n,
        gap: gap.is_finite().then_some(gap),
        steps,
        extraction,
        bob_gain: problem.irs.array_factor(&problem.bob, &phases),
        sdr_bob_gain: Some(sdr_bob_gain),
        sdr_objective: Some(sdr_objective),
        objective,
        aligned_objective,
    };
    (phases, report)
}

/// tr(c̄cᵀ W) = cᵀ W c̄: the gain toward c of a relaxed W (|cᵀu|² for W = uuᴴ).
fn trace_gain(c: &[Complex<f64>], w: &DMatrix<Complex<f64>>) -> f64 {
    let cv = DVector::from_column_slice(c);
    (cv.transpose() * w * cv.map(|z| z.conj()))[(0, 0)].re
}

/// The beam block: Algorithm 1 for every slot, then the powers for the new phases.
pub struct Beam;

impl Block for Beam {
    fn kind(&self) -> BlockKind {
        BlockKind::Beam
    }

    fn propose(
        &self,
        scene: &Scene,
        solver: &SolverSettings,
        slots: &[Slot],
    ) -> Result<(Vec<Slot>, Outcome), PlanError> {
        optimise(scene, solver, slots)
    }
}

/// The beam block: every slot's phases by Algorithm 1 (slots in parallel), then the powers
/// re-optimised for them (P2), so that a lower leakage shows as a higher covert cap.
pub fn optimise(scene: &Scene, solver: &SolverSettings, slots: &[Slot]) -> Result<(Vec<Slot>, Outcome), PlanError> {
    use rayon::prelude::*;
    // Under the L² bound the leakage does not enter P3: its optimum is Bob's gain L², which
    // the aligned phases reach (tests/integration/sdr.rs checks that the SDP agrees), so the block keeps
    // them without solving the 2L×2L programs.
    if solver.covertness == Covertness::Bound {
        let l2 = scene.irs.aligned_gain();
        let beam = (0..slots.len())
            .map(|n| BeamSlot {
                slot: n,
                gap: Some(0.0),
                steps: 0,
                extraction: Extraction::Aligned,
                bob_gain: l2,
                sdr_bob_gain: Some(l2),
                sdr_objective: Some(l2),
                objective: l2,
                aligned_objective: l2,
            })
            .collect();
        let outcome = Outcome { beam, ..Outcome::default() };
        let mut out = slots.to_vec();
        beam::align(scene, &mut out);
        return Ok((out, outcome));
    }
    let results: Vec<(Vec<f64>, BeamSlot, Outcome)> = slots
        .par_iter()
        .enumerate()
        .with_max_len(1)
        .map(|(n, _)| {
            let mut outcome = Outcome::default();
            let (phases, report) = slot(scene, solver, slots, n, &mut outcome);
            (phases, report, outcome)
        })
        .collect();
    let mut out = slots.to_vec();
    let mut outcome = Outcome::default();
    let mut reports = Vec::with_capacity(slots.len());
    for (s, (phases, report, o)) in out.iter_mut().zip(results) {
        // On the surface's grid: what its elements apply anyway, which every array factor
        // above already counted.
        s.irs_phases = scene.irs.on_grid(&phases);
        outcome.absorb(&o);
        reports.push(report);
    }
    let (out, power) = power::optimise(scene, solver, &out)?;
    outcome.absorb(&power);
    outcome.beam = reports;
    Ok((out, outcome))
}
