//! Sub-problem II, power allocation, in its exact form.
//!
//! With α binary, C7 is p_a[n] ≤ cap_n·p̂_j[n] (erratum E8) and the rate grows with p_a, so
//! p_a = cap_n·p̂_j is optimal (with p̂_j ≤ p_a^max/cap_n so that p_a stays within its cap).
//! Bob's SINR is then a concave function of p̂_j alone,
//!   s = cap·G·p̂/(g p̂/2 + σ²) = M·(1 − 1/(β p̂ + 1)),  M = 2 cap G/g,  β = g/(2σ²),
//! and (P2) becomes one concave program: maximise min_k (1/N) Σ A_n ln(1 + s_n) subject to
//! Σ (1 + cap_n) p̂_n ≤ p_tot and the per-slot caps.
//!
//! The paper scene is jamming-limited (β p̂ ~ 10⁶), so s depends on p̂ only through a term of
//! relative size 10⁻⁶; written directly the program is badly conditioned. In the log domain
//! it is not: with p̂ = x_ref·x̂ and ℓ ≤ ln(x̂ + 1/(β x_ref)) (so e^{−ℓ} ≥ 1/(β p̂ + 1)/(β x_ref)⁻¹),
//!   e^{r} + (M/(β x_ref))·e^{−ℓ} ≤ 1 + M   ⇔   r ≤ ln(1 + s),
//! three exponential cones per slot with O(1) variables.
//!
//! The paper's own (P2.2) is offered too ([`PowerForm::Paper`]): SCA on
//! ln(1 + B p_a + C p̂) − ln(1 + C p̂) with the second term linearised at p̂^lo (f₂), α binary
//! so the covertness is linear (E8) and 1/N counted once (E15). It reaches the exact form's
//! point only slowly, because C·p̂ ≫ 1 makes each linearised step tiny.
use super::Block;
use crate::conic::{Affine, Program, Solution, SolveStats, Var};
use crate::plan::{slot_power_on, BlockKind, Slot};
use crate::planner::covert_cap::{capped_p_a, judged_gains};
use crate::planner::drift;
use crate::planner::error::{BlockProblem, PlanError};
use crate::planner::sca::{self, Failed, Loop, Outcome};
use crate::scene::Scene;
use crate::settings::SolverSettings;

pub use crate::settings::PowerForm;

/// The power block.
pub struct Power;

impl Block for Power {
    fn kind(&self) -> BlockKind {
        BlockKind::Power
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

/// SCA steps of the paper's form, at most (it stops at `paper_power_tolerance`).
pub const PAPER_FORM_MAX_STEPS: usize = 300;

/// Jamming at its largest p̂ below this fraction of the noise (β·x_max) is counted as noise
/// at that largest p̂ (a lower bound on the SINR within 10⁻⁴ of it).
const NOISE_LIMITED: f64 = 1e-4;

/// Bob's SINR ceiling M above which the exact form's rate rows are divided by 1 + M.
const ROW_SCALE_ABOVE: f64 = 1e2;

/// Per-slot constants of (P2).
struct Coef {
    /// The covert cap on p_a/p̂_j.
    cap: f64,
    /// Bob's cascaded gain with the slot's phases, and his jamming gain.
    signal_gain: f64,
    jam_gain: f64,
    /// Upper bound on p̂_j: its own cap, and p_a^max/cap.
    x_max: f64,
    /// Whether the slot can carry rate at all (a covert cap and a path to Bob).
    live: bool,
    /// Scale of p̂_j in the programs.
    x_ref: f64,
    /// Weight of ln(1 + SINR) in mAEE: W/(N ln 2 (P_r + P_j)), in Mb/s per 100 W.
    a: f64,
}

fn coefficients(scene: &Scene, solver: &SolverSettings, slots: &[Slot]) -> Result<Vec<Coef>, PlanError> {
    let n = slots.len();
    let x_mean = scene.power.p_total_w / (2.0 * n as f64);
    let mut coefs = Vec::with_capacity(n);
    for (i, s) in slots.iter().enumerate() {
        let gains = judged_gains(scene, solver, slots, i, &s.irs_phases);
        let cap = gains.covert_cap(scene, s.ue);
        let signal_gain = gains.cascaded[s.ue] * gains.array[s.ue] * drift::of_slot(scene, solver, slots, i);
        let jam_gain = gains.jam[s.ue];
        // A building may leave a slot no covert power (cap 0: a Willie hears the UIRS
        // unjammed) or no path to Bob (G = 0): it transmits nothing. One may shield Bob from
        // the jammer (g = 0). Anything else is degenerate.
        if cap.is_nan()
            || !(signal_gain >= 0.0)
            || !(jam_gain >= 0.0)
            || (scene.buildings.is_empty() && !(cap > 0.0 && signal_gain > 0.0 && jam_gain > 0.0))
        {
            return Err(PlanError::Block {
                block: BlockKind::Power,
                slot: Some(i),
                problem: BlockProblem::Data(format!(
                    "degenerate gains (cap {cap:e}, G {signal_gain:e}, g {jam_gain:e})"
                )),
            });
        }
        // With no Willie (cap = ∞) only p_a's own limit binds.
        let cap = cap.min(1e12);
        let x_max = scene.power.p_j_max_w.min(scene.power.p_a_max_w / cap);
        coefs.push(Coef {
            live: cap > 0.0 && signal_gain > 0.0,
            cap,
            signal_gain,
            jam_gain,
            x_max,
            x_ref: x_mean.min(x_max),
            a: scene.radio.bandwidth_hz
                / 1e6
                / std::f64::consts::LN_2
                / (slot_power_on(scene, solver.objective_over, slots, i) / 100.0)
                / scene.objective_slots() as f64,
        });
    }
    Ok(coefs)
}

/// Each UE's share of a leg's slots before it, in the programs' Mb/s per 100 W (0 but in a
/// leg): where the per-UE sums start.
fn per_ue_before(scene: &Scene) -> Vec<Affine> {
    scene.maee_before().iter().map(|c| Affine::constant(c / 1e4)).collect()
}

/// Maximises min_k of the per-UE sums (ties broken toward their mean, so that slots of UEs
/// that do not bind still get sensible power) and solves.
fn solve_max_min(
    mut prog: Program,
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    per_ue: Vec<Affine>,
) -> Result<Solution, Failed> {
    let t = prog.var();
    let before = scene.maee_before();
    let served: Vec<usize> =
        (0..scene.ues.len()).filter(|&b| before[b] > 0.0 || slots.iter().any(|s| s.ue == b)).collect();
    let mut objective = Affine::from(t);
    for &b in &served {
        prog.le(t, per_ue[b].clone());
        objective = objective + per_ue[b].clone() * (1e-3 / served.len() as f64);
    }
    prog.maximize(objective);
    prog.solve(&solver.limits()).map_err(|e| Failed::solve(BlockKind::Power, e))
}

/// Proposes new (p_a, p̂_j) for every slot with schedule, positions and phases fixed.
pub fn optimise(scene: &Scene, solver: &SolverSettings, slots: &[Slot]) -> Result<(Vec<Slot>, Outcome), PlanError> {
    let coefs = coefficients(scene, solver, slots)?;
    match solver.power_form {
        PowerForm::Exact => exact(scene, solver, slots, &coefs),
        PowerForm::Paper => paper(scene, solver, slots, &coefs),
    }
}

fn exact(
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    coefs: &[Coef],
) -> Result<(Vec<Slot>, Outcome), PlanError> {
    let noise = scene.radio.noise_w;
    let mut prog = Program::new();
    let mut spend = Affine::constant(0.0);
    let mut per_ue = per_ue_before(scene);
    let mut x_vars = Vec::with_capacity(coefs.len());
    for (i, c) in coefs.iter().enumerate() {
        let x = prog.var(); // p̂ / x_ref
        if !c.live {
            // Nothing to carry: no power spent.
            prog.le(x, 0.0);
            prog.nonneg(x.into());
            x_vars.push(x);
            continue;
        }
        prog.nonneg(x.into());
        prog.le(x, c.x_max / c.x_ref);
        spend = spend + x * ((1.0 + c.cap) * c.x_ref);
        let r = rate_row(&mut prog, x, c.cap * c.signal_gain, c.jam_gain, c.x_max, c.x_ref, noise);
        per_ue[slots[i].ue] = per_ue[slots[i].ue].clone() + r * c.a;
        x_vars.push(x);
    }
    crate::planner::covert_cap::budget_row(&mut prog, scene, spend);
    let sol = solve_max_min(prog, scene, solver, slots, per_ue).map_err(|f| f.error)?;
    let powers: Vec<(f64, f64)> = coefs
        .iter()
        .zip(&x_vars)
        .map(|(c, &x)| {
            let p_j = if c.live { (sol.get(x) * c.x_ref).clamp(0.0, c.x_max) } else { 0.0 };
            (capped_p_a(solver, c.cap, p_j), p_j)
        })
        .collect();
    let mut outcome = Outcome::default();
    outcome.count(&sol.stats());
    Ok((with_powers(scene, slots, &powers), outcome))
}

/// A variable r ≤ ln(1 + s) for Bob's SINR s = G·p̂/(g·p̂/2 + σ²) at p̂ = x_ref·x ≤ x_max,
/// with G = cap·|h̃|²A (p_a at its cap).
fn rate_row(prog: &mut Program, x: Var, gain: f64, jam_gain: f64, x_max: f64, x_ref: f64, noise: f64) -> Var {
    let beta = jam_gain / (2.0 * noise);
    if beta * x_max <= NOISE_LIMITED {
        // Bob shielded from the jammer, or its jamming below σ²·NOISE_LIMITED wherever p̂
        // may go (a cap so large that p̂ = p_a/cap is all but 0): SINR ≥ G·p̂/σ'² with
        // σ'² = σ² + g·x_max/2, r ≤ ln(1 + c·x) as r − ln c ≤ ln(x + 1/c) (c = G·x_ref/σ'²
        // large: scaled as ℓ below). The jammed form would need M = 2G/g, astronomically
        // large there, and its row divided by 1 + M leaves r all but free.
        let c = gain * x_ref / (noise + jam_gain * x_max / 2.0);
        let r = prog.var();
        prog.log_le(Affine::from(r) - c.ln(), x + 1.0 / c);
        return r;
    }
    let m = 2.0 * gain / jam_gain;
    let ell = prog.var(); // ≤ ln(β p̂ + 1) − ln(β x_ref)
    let e_neg = prog.var(); // ≥ e^{−ℓ}
    let e_pos = prog.var(); // ≥ e^{r}
    let r = prog.var(); // ≤ ln(1 + s)
    let delta = 1.0 / (beta * x_ref);
    prog.log_le(ell, x + delta);
    prog.exp_cone(-Affine::from(ell), 1.0, e_neg);
    // e^{r} + Mδ e^{−ℓ} ≤ 1 + M. Where M is large (the exact leakage makes it reach 10⁸)
    // the row is divided by 1 + M, or clarabel ends short of progress; below (the L²
    // bound keeps M under 100 on the paper scenes) it is left as it is, which keeps
    // those plans bit for bit as they were.
    let ln_scale = if m > ROW_SCALE_ABOVE { m.ln_1p() } else { 0.0 };
    prog.exp_cone(Affine::from(r) - ln_scale, 1.0, e_pos);
    prog.le(e_pos + e_neg * (m * delta * (-ln_scale).exp()), (1.0 + m) * (-ln_scale).exp());
    r
}

fn paper(
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    coefs: &[Coef],
) -> Result<(Vec<Slot>, Outcome), PlanError> {
    // The first step's failure is the block's; later ones end the SCA at the last kept point.
    let first = paper_step(scene, solver, slots, coefs)
        .map_err(|f| crate::planner::covert_cap::with_budget_hint(scene, f.error))?;
    let mut first = Some(first);
    let how = Loop { trust: None, tolerance: solver.paper_power_tolerance, max_steps: PAPER_FORM_MAX_STEPS };
    Ok(sca::run(scene, solver, slots, how, |current, _| match first.take() {
        Some(step) => Ok(step),
        None => paper_step(scene, solver, current, coefs),
    }))
}

/// One step of (P2.2) at the local point `current`.
fn paper_step(
    scene: &Scene,
    solver: &SolverSettings,
    current: &[Slot],
    coefs: &[Coef],
) -> Result<(Vec<Slot>, SolveStats), Failed> {
    let noise = scene.radio.noise_w;
    let mut prog = Program::new();
    let mut spend = Affine::constant(0.0);
    let mut per_ue = per_ue_before(scene);
    let mut vars: Vec<(Var, Var)> = Vec::with_capacity(coefs.len());
    for (i, c) in coefs.iter().enumerate() {
        let b = c.signal_gain / noise;
        let cc = c.jam_gain / (2.0 * noise);
        let x_lo = current[i].p_j_hat;
        let d = 1.0 + cc * x_lo;
        let (pa, pj, r) = (prog.var(), prog.var(), prog.var()); // p_a/x_ref, p̂/x_ref, ≤ ln((1 + B p_a + C p̂)/D)
        prog.nonneg(pa.into());
        prog.nonneg(pj.into());
        prog.le(pa, scene.power.p_a_max_w / c.x_ref);
        prog.le(pj, scene.power.p_j_max_w / c.x_ref);
        // C7 with α binary (E8): p_a ≤ cap·p̂_j.
        prog.le(pa, pj * c.cap);
        spend = spend + (pa + pj) * c.x_ref;
        prog.log_le(r, Affine::constant(1.0 / d) + pa * (b * c.x_ref / d) + pj * (cc * c.x_ref / d));
        // ln(1 + B p_a + C p̂) − f₂(p̂, p̂^lo): the ln D terms cancel.
        let term = Affine::from(r) - (Affine::from(pj) * c.x_ref - x_lo) * (cc / d);
        per_ue[current[i].ue] = per_ue[current[i].ue].clone() + term * c.a;
        vars.push((pa, pj));
    }
    crate::planner::covert_cap::budget_row(&mut prog, scene, spend);
    let sol = solve_max_min(prog, scene, solver, current, per_ue)?;
    let powers: Vec<(f64, f64)> = coefs
        .iter()
        .zip(&vars)
        .map(|(c, &(pa, pj))| {
            let p_j = (sol.get(pj) * c.x_ref).clamp(0.0, scene.power.p_j_max_w);
            let p_a = (sol.get(pa) * c.x_ref).clamp(0.0, scene.power.p_a_max_w).min(capped_p_a(solver, c.cap, p_j));
            (p_a, p_j)
        })
        .collect();
    Ok((with_powers(scene, current, &powers), sol.stats()))
}

/// The slots with new powers, scaled back by a hair where solver tolerance overspent the
/// budget (restrictive).
pub fn with_powers(scene: &Scene, slots: &[Slot], powers: &[(f64, f64)]) -> Vec<Slot> {
    let budget = scene.power.p_total_w;
    let spent: f64 = powers.iter().map(|(a, j)| a + j).sum();
    let f = if spent > budget { budget / spent * (1.0 - 1e-12) } else { 1.0 };
    let mut out = slots.to_vec();
    for (s, &(p_a, p_j)) in out.iter_mut().zip(powers) {
        s.p_a = p_a * f;
        s.p_j_hat = p_j * f;
    }
    out
}
