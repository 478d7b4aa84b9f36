//! Appendix A: scheduling and power in one block, the paper's (P̃3.1), in place of (P1.1) and
//! (P2) when `schedule_power = "joint"`.
//!
//! (P̃3) writes the problem with slacks w_k[n] ≤ ln(1 + SINR_k[n]), s_k[n] ≤ the covertness
//! term of (P2), and r[n] ≤ p_a[n]·p̂_j[n]:
//!
//!   maximise ψ  s.t.  (1/N) Σ_n A_n α_k[n] w_k[n] ≥ ψ ∀k,  Σ_k α_k[n] s_k[n] ≥ 1 − ε ∀n,
//!   1 − s_k[n] ≥ D_{k,n} p_a[n]²/r[n] (quadratic over linear: convex), C4 (Σ_k α = 1, E7), C6,
//!
//! with D_{k,n} = ε/cap_{k,n} (E8: the tightest Willie's), so that at binary α the covertness
//! rows are p_a ≤ cap·p̂_j. (P̃3.1) makes it convex at a local point: Lemma xy's lower bound
//! ([`super::bilinear`]) on α·w and p_a·p̂_j, and on α·s (written, identically, as its upper
//! bound on α·(1 − s), E22); ln(1 + B p_a + C p̂) − ln(1 + C p̂) with the second logarithm
//! linearised at p̂⁰ (as (P2.2)); and the penalty of (P1.1) on the relaxed binaries, μη with
//! η ≥ Σ (1 − 2α⁰)α + (α⁰)². The next local point takes w and 1 − s at their true values for
//! the solved powers, so it is feasible and the relaxed objective never drops.
//!
//! Among buildings a pair may be dead: its Bob hidden from the UIRS (B = 0), or one of its
//! Willies hearing the UIRS with no jamming to hide it (cap 0, D infinite). A dead pair is
//! never scheduled where its slot has a live one, and a slot with none stays as it is, silent
//! (p_a = 0). The local point starts consistent with that: a slot scheduled to a dead pair
//! starts silent, at its live pair of largest B, so that every switch the program makes is
//! from a covert point (Lemma xy's bound on α·(1 − s) costs a switch to a pair its full
//! detection term at the local powers, whatever the new p_a).
//!
//! Lemma xy is applied to scaled variables, which keeps it a global bound: w and 1 − s by
//! their local values per pair, p_a and p̂_j by theirs per slot. Unscaled, p_a ≪ p̂_j under
//! the L² bound, and the bound's gap ¼(Δp_a + Δp̂_j)² would be ruled by p̂_j's step.
//!
//! A pair's gains are those with the IRS aligned to that UE, except the slot's own Bob, who
//! keeps the slot's phases (as in (P1.1)); a slot whose Bob changes is re-aligned. Once the
//! schedule is binary, each step's rounded point is a candidate under the planner's one
//! acceptance rule, and the best one is the block's proposal.

use super::{beam, bilinear, Block};
use crate::conic::{Affine, Program, Var};
use crate::plan::{metrics, slot_power_on, BlockKind, InnerStep, Slot, Termination};
use crate::planner::covert_cap::{capped_p_a, judged_gains, toward_every_ue};
use crate::planner::error::{BlockProblem, PlanError};
use crate::planner::penalty::{self, Flow, Penalty};
use crate::planner::sca::{self, Outcome};
use crate::scene::Scene;
use crate::settings::SolverSettings;

/// Appendix A's block: scheduling and power in one program.
pub struct SchedulePower;

impl Block for SchedulePower {
    fn kind(&self) -> BlockKind {
        BlockKind::SchedulePower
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

/// One (UE, slot) pair's constants: SINR = B p_a / (C p̂_j + 1), covertness term
/// s = 1 − D p_a/p̂_j.
#[derive(Debug, Clone, Copy)]
struct Pair {
    b: f64,
    c: f64,
    d: f64,
}

impl Pair {
    /// Can carry nothing covertly: no rate at any power (B = 0), or detected at any power
    /// (D infinite).
    fn dead(&self) -> bool {
        self.b == 0.0 || self.d.is_infinite()
    }

    /// ln(1 + SINR) at the powers p_a, p̂_j.
    fn rate(&self, p_a: f64, p_j: f64) -> f64 {
        (self.b * p_a / (self.c * p_j + 1.0)).ln_1p()
    }

    /// The detection term D p_a/p̂_j (0 at p_a = 0, a dead pair's too).
    fn detection(&self, p_a: f64, p_j: f64) -> f64 {
        if p_a == 0.0 {
            0.0
        } else {
            self.d * p_a / p_j
        }
    }
}

/// A local point of the SCA: the relaxed schedule, the powers, and w, u = 1 − s at their true
/// values.
#[derive(Debug, Clone)]
struct Local {
    alpha: Vec<Vec<f64>>,
    p_a: Vec<f64>,
    p_j: Vec<f64>,
    w: Vec<Vec<f64>>,
    /// The detection term D p_a/p̂_j of each pair.
    u: Vec<Vec<f64>>,
}

impl Local {
    fn at(pairs: &[Vec<Pair>], alpha: Vec<Vec<f64>>, p_a: Vec<f64>, p_j: Vec<f64>, floor: f64) -> Local {
        let w = pairs.iter().enumerate().map(|(n, row)| row.iter().map(|q| q.rate(p_a[n], p_j[n])).collect()).collect();
        let u = pairs
            .iter()
            .enumerate()
            .map(|(n, row)| row.iter().map(|q| q.detection(p_a[n], p_j[n].max(floor))).collect())
            .collect();
        Local { alpha, p_a, p_j, w, u }
    }

    /// Σ α(1 − α): zero exactly when the schedule is binary.
    fn fractional(&self) -> f64 {
        self.alpha.iter().flatten().map(|a| a * (1.0 - a)).sum()
    }
}

/// The variables of one step that the next local point needs.
struct StepVars {
    alpha: Vec<Vec<Var>>,
    p_a: Vec<Var>,
    p_j: Vec<Var>,
    /// Their scales: p_a = σ_a x̃, p̂_j = σ_j ỹ.
    sigma_a: Vec<f64>,
    sigma_j: Vec<f64>,
    psi: Var,
}

/// Proposes a new schedule and powers with positions fixed; phases follow a changed Bob.
pub fn optimise(scene: &Scene, solver: &SolverSettings, slots: &[Slot]) -> Result<(Vec<Slot>, Outcome), PlanError> {
    let k = scene.ues.len();
    let noise = scene.radio.noise_w;
    let mut pairs = Vec::with_capacity(slots.len());
    for i in 0..slots.len() {
        let row: Vec<Pair> = toward_every_ue(scene, solver, slots, i)
            .iter()
            .map(|t| Pair { b: t.cascaded * t.array / noise, c: t.jam / (2.0 * noise), d: scene.epsilon / t.cap })
            .collect();
        if row.iter().any(|q| !(q.b >= 0.0 && q.b.is_finite() && q.c >= 0.0 && q.c.is_finite() && q.d >= 0.0)) {
            return Err(PlanError::Block {
                block: BlockKind::SchedulePower,
                slot: Some(i),
                problem: BlockProblem::Data("degenerate gains toward some UE".into()),
            });
        }
        pairs.push(row);
    }
    // Rate weights A_n/N, in Mb/s per 100 W as in (P2).
    let n = slots.len() as f64;
    let a: Vec<f64> = (0..slots.len())
        .map(|i| {
            let p = slot_power_on(scene, solver.objective_over, slots, i);
            scene.radio.bandwidth_hz / 1e6 / std::f64::consts::LN_2 / (p / 100.0) / scene.objective_slots() as f64
        })
        .collect();
    let floor = 1e-9 * scene.power.p_total_w / n;

    // The start's schedule and powers, except that a slot scheduled to a dead pair starts
    // silent, at its live pair of largest B where it has one (the module's note).
    let (mut ue0, mut pa0) = (Vec::with_capacity(slots.len()), Vec::with_capacity(slots.len()));
    for (s, row) in slots.iter().zip(&pairs) {
        if row[s.ue].dead() {
            let live = (0..k).filter(|&b| !row[b].dead()).max_by(|&x, &y| row[x].b.total_cmp(&row[y].b));
            ue0.push(live.unwrap_or(s.ue));
            pa0.push(0.0);
        } else {
            ue0.push(s.ue);
            pa0.push(s.p_a);
        }
    }
    let alpha0 = ue0.iter().map(|&u| (0..k).map(|b| if b == u { 1.0 } else { 0.0 }).collect()).collect();
    let mut local = Local::at(&pairs, alpha0, pa0, slots.iter().map(|s| s.p_j_hat).collect(), floor);
    // ψ's scale: the UEs' mean weighted rate at the start (where that is 0, at the reference
    // powers of each slot's best pair), so that ψ ~ 1 and μ means the same on every scene.
    let scale = {
        let mut per_ue = vec![0.0; k];
        let mut reference = vec![0.0; k];
        for (i, row) in pairs.iter().enumerate() {
            per_ue[ue0[i]] += a[i] * local.w[i][ue0[i]];
            let refs = Scales::at(scene, row, local.p_a[i], local.p_j[i], floor);
            for (b, q) in row.iter().enumerate() {
                reference[b] += a[i] * refs.rate(q, local.w[i][b]) / k as f64;
            }
        }
        let start = per_ue.iter().sum::<f64>() / k as f64;
        if start > 0.0 {
            start
        } else {
            (reference.iter().sum::<f64>() / k as f64).max(f64::MIN_POSITIVE)
        }
    };

    let mut outcome = Outcome::default();
    let mut best: Option<(Vec<Slot>, f64)> = None;
    let baseline = metrics(scene, solver.objective_over, slots).maee;
    let mut last_psi: Option<f64> = None;
    let penalty = Penalty::from_zero(solver.penalty.start, solver.penalty.growth);
    outcome.termination = penalty::run(penalty, solver.joint.max_steps, |step, mu| {
        let (prog, vars) = step_program(scene, &pairs, &a, scale, &local, mu, floor);
        let sol = match prog.solve(&solver.limits()) {
            Ok(sol) => sol,
            Err(e) if step == 0 => {
                return Err(crate::planner::covert_cap::with_budget_hint(
                    scene,
                    PlanError::Block { block: BlockKind::SchedulePower, slot: None, problem: e.into() },
                ))
            }
            Err(e) => {
                outcome.count(&e.stats());
                return Ok(Flow::Stop(Termination::SolverFailure));
            }
        };
        outcome.count(&sol.stats());
        let alpha = vars.alpha.iter().map(|row| row.iter().map(|&v| sol.get(v).clamp(0.0, 1.0)).collect()).collect();
        let p_a = vars
            .p_a
            .iter()
            .zip(&vars.sigma_a)
            .map(|(&v, sg)| (sol.get(v) * sg).clamp(0.0, scene.power.p_a_max_w))
            .collect();
        let p_j = vars
            .p_j
            .iter()
            .zip(&vars.sigma_j)
            .map(|(&v, sg)| (sol.get(v) * sg).clamp(0.0, scene.power.p_j_max_w))
            .collect();
        local = Local::at(&pairs, alpha, p_a, p_j, floor);
        let psi = sol.get(vars.psi);
        let binary = local.fractional() < solver.penalty.binary_tolerance;
        if binary || step + 1 == solver.joint.max_steps {
            let candidate = rounded(scene, solver, slots, &local);
            let value = best.as_ref().map_or(baseline, |b| b.1);
            let kept = sca::accept(scene, solver, value, &candidate);
            outcome.steps.push(InnerStep { trust_m: 0.0, maee: kept.map(|m| m.maee), accepted: kept.is_some() });
            if let Some(m) = kept {
                best = Some((candidate, m.maee));
            }
        }
        if !binary {
            return Ok(Flow::Relaxed);
        }
        if last_psi.is_some_and(|p| sca::relative_gain(p, psi) < solver.joint.tolerance) {
            return Ok(Flow::Stop(Termination::Converged));
        }
        last_psi = Some(psi);
        Ok(Flow::Binary)
    })?;
    Ok((best.map_or_else(|| slots.to_vec(), |b| b.0), outcome))
}

/// (P̃3.1) at the local point.
fn step_program(
    scene: &Scene,
    pairs: &[Vec<Pair>],
    a: &[f64],
    scale: f64,
    local: &Local,
    mu: f64,
    floor: f64,
) -> (Program, StepVars) {
    let k = scene.ues.len();
    let mut prog = Program::new();
    let psi = prog.var();
    let eta = prog.var();
    // A leg's slots before it, as constants in ψ's units.
    let mut per_ue: Vec<Affine> = scene.maee_before().iter().map(|c| Affine::constant(c / 1e4 / scale)).collect();
    let mut penalty = Affine::constant(0.0);
    let mut spend = Affine::constant(0.0);
    let mut vars =
        StepVars { alpha: Vec::new(), p_a: Vec::new(), p_j: Vec::new(), sigma_a: Vec::new(), sigma_j: Vec::new(), psi };
    for (n, row) in pairs.iter().enumerate() {
        let (pa0, pj0) = (local.p_a[n], local.p_j[n]);
        let refs = Scales::at(scene, row, pa0, pj0, floor);
        let (sa, sj) = (refs.p_a, refs.p_j);
        let (x, y, r) = (prog.var(), prog.var(), prog.var()); // p_a/σ_a, p̂_j/σ_j, r/(σ_a σ_j)
        prog.nonneg(x.into());
        prog.nonneg(y.into());
        prog.le(x, scene.power.p_a_max_w / sa);
        prog.le(y, scene.power.p_j_max_w / sj);
        spend = spend + x * sa + y * sj;

        let mut one = Affine::constant(-1.0);
        let mut covert = Affine::constant(0.0); // Σ_k α_k u_k ≤ ε
        let mut alpha_row = Vec::with_capacity(k);
        let silent = refs.silent;
        if silent {
            // p_a = 0 and r = 0: only live pairs' covertness rows hold r from below, and left
            // free it would be a ray that leaves the dual no interior.
            prog.eq(x.into());
            prog.eq(r.into());
        } else {
            bilinear::at_most_lower(&mut prog, r, x, y, pa0 / sa, pj0 / sj);
        }
        for (b, q) in row.iter().enumerate() {
            let (alpha0, w0, u0) = (local.alpha[n][b], local.w[n][b], local.u[n][b]);
            let alpha = prog.var();
            alpha_row.push(alpha);
            if silent {
                prog.eq(Affine::from(alpha) - alpha0);
            } else if q.dead() {
                prog.eq(alpha.into());
            } else {
                prog.nonneg(alpha.into());
                prog.le(alpha, 1.0);
            }
            one = one + alpha;
            penalty = penalty + alpha * (1.0 - 2.0 * alpha0) + alpha0 * alpha0;
            if q.dead() {
                continue;
            }

            // Rate: w_ref·ŵ ≤ ln(1 + B p_a + C p̂) − [ln d + C(p̂ − p̂⁰)/d], d = 1 + C p̂⁰. The
            // first logarithm's argument is divided by its value at p_a = σ_a, p̂ = p̂⁰, d·e⁰
            // (e⁰ = 1 + B σ_a/d, the local point's 1 + SINR⁰ but where p_a⁰ = 0), so that its
            // row is O(1) whatever C p̂ (≫ 1 on the paper scene, 0 where the UCJ is hidden from
            // Bob) and the SINR (10⁸ with the SDR's phases under the exact leakage) are.
            let w_ref = refs.rate(q, w0);
            let (w, ln_rate) = (prog.var(), prog.var()); // ln_rate ≤ ln((1 + B p_a + C p̂)/(d e⁰))
            let d = 1.0 + q.c * pj0;
            let de = d * (1.0 + q.b * sa / d);
            prog.log_le(ln_rate, Affine::constant(1.0 / de) + x * (q.b * sa / de) + y * (q.c * sj / de));
            let ln_e0 = (q.b * sa / d).ln_1p();
            prog.le(w * w_ref, Affine::from(ln_rate) + ln_e0 - (Affine::from(y) * sj - pj0) * (q.c / d));
            let gain = prog.var(); // ≤ α·ŵ
            bilinear::at_most_lower(&mut prog, gain, alpha, w, alpha0, w0 / w_ref);
            per_ue[b] = per_ue[b].clone() + gain * (a[n] * w_ref / scale);

            // Covertness in u = 1 − s (the detection term D p_a/p̂_j), scaled by its local
            // value u⁰: ũ·r̃ ≥ (D σ_a/(σ_j u⁰))·x̃², 1 at the local point. With Σ_k α_k = 1,
            // Σ_k α_k s_k ≥ 1 − ε is Σ_k α_k u_k ≤ ε, and Lemma xy's upper bound on α·u is
            // its lower bound on α·s, gap ¼(Δα − Δu)² in both (E22): written in u, a pair far
            // from covert (u⁰ ~ 10⁴ after the SDR's phases) carries no ¼(s⁰)² constants that
            // cancel.
            let u_ref = refs.detection(q, u0);
            let u = prog.var();
            prog.rotated_soc(u, r, vec![x * (q.d * sa / (sj * u_ref)).sqrt()]);
            let heard = prog.var(); // ≥ α·ũ
            bilinear::at_least_upper(&mut prog, heard, alpha, u, alpha0, u0 / u_ref);
            covert = covert + heard * u_ref;
        }
        if !silent {
            // (In a silent slot α is fixed, and Σ α = 1 would repeat those rows.)
            prog.eq(one);
            prog.le(covert, scene.epsilon);
        }
        vars.alpha.push(alpha_row);
        vars.p_a.push(x);
        vars.p_j.push(y);
        vars.sigma_a.push(sa);
        vars.sigma_j.push(sj);
    }
    crate::planner::covert_cap::budget_row(&mut prog, scene, spend);
    // max ψ − μη, ties toward the UEs' mean (as (P2)), so that UEs that do not bind still
    // get sensible slots and power.
    let mut objective = Affine::from(psi) - Affine::from(eta) * mu;
    for e in &per_ue {
        prog.le(psi, e.clone());
        objective = objective + e.clone() * (1e-3 / k as f64);
    }
    prog.le(penalty, eta);
    prog.nonneg(eta.into());
    prog.maximize(objective);
    (prog, vars)
}

/// One slot's scales for the scaled variables of Lemma xy. Any positive scale keeps its
/// bounds global; these keep the program's rows O(1) where the local point has none (p_a⁰ = 0:
/// a slot a start left silent among buildings).
struct Scales {
    p_a: f64,
    p_j: f64,
    /// No live pair: the slot stays silent.
    silent: bool,
}

impl Scales {
    /// p̂_j's scale is its local value; p_a's too, or where that is 0, the largest covert p_a
    /// of the slot's live pairs at p̂_j⁰ (p_a's cap in a silent slot).
    fn at(scene: &Scene, row: &[Pair], pa0: f64, pj0: f64, floor: f64) -> Scales {
        let p_j = pj0.max(floor);
        let silent = row.iter().all(Pair::dead);
        let p_a = if silent {
            scene.power.p_a_max_w
        } else if pa0 >= floor {
            pa0
        } else {
            let covert = |q: &Pair| if q.d > 0.0 { scene.epsilon * p_j / q.d } else { f64::INFINITY };
            row.iter().filter(|q| !q.dead()).map(covert).fold(0.0, f64::max).min(scene.power.p_a_max_w).max(floor)
        };
        Scales { p_a, p_j, silent }
    }

    /// A pair's rate reference: its local rate w⁰, or where that is 0, its rate at p_a = σ_a.
    fn rate(&self, q: &Pair, w0: f64) -> f64 {
        if w0 > 1e-6 {
            w0
        } else {
            q.rate(self.p_a, self.p_j).max(1e-6)
        }
    }

    /// A pair's detection reference: its local D p_a⁰/p̂_j⁰, or where that is 0, its value at
    /// p_a = σ_a.
    fn detection(&self, q: &Pair, u0: f64) -> f64 {
        if u0 > 0.0 {
            u0.max(1e-12)
        } else {
            q.detection(self.p_a, self.p_j).max(1e-12)
        }
    }
}

/// The binary point of `local`: each slot's UE with the largest α, p_a within that UE's covert
/// cap, the budget kept, the phases re-aligned where the Bob changed.
fn rounded(scene: &Scene, solver: &SolverSettings, slots: &[Slot], local: &Local) -> Vec<Slot> {
    let mut out = slots.to_vec();
    let mut powers = Vec::with_capacity(slots.len());
    for i in 0..out.len() {
        let s = &mut out[i];
        let ue = (0..scene.ues.len()).max_by(|&x, &y| local.alpha[i][x].total_cmp(&local.alpha[i][y])).unwrap_or(s.ue);
        if ue != s.ue {
            s.ue = ue;
            beam::align(scene, std::slice::from_mut(s));
        }
        let cap = judged_gains(scene, solver, &out, i, &out[i].irs_phases).covert_cap(scene, ue);
        let p_j = local.p_j[i];
        powers.push((local.p_a[i].min(capped_p_a(solver, cap, p_j)), p_j));
    }
    super::power::with_powers(scene, &out, &powers)
}
