//! The joint trajectory–power blocks (beyond the paper): each trajectory block of (P4.2)/(P5.2)
//! also carries the log-powers a[n] = ln p_a[n] and b[n] = ln p̂_j[n].
//!
//! After the power block p_a sits at its covert cap in every slot, so a block that holds p_a
//! fixed may only move a UAV where no Willie's leakage-to-jamming ratio grows: the ascent
//! direction "move and raise p_a" belongs to no block of the paper's. Here it belongs to both
//! trajectory blocks. With φ(d) = ρ ln d + κd (so a gain is c·e^{−φ(d)}):
//!
//! - **Rate.** S ≤ ln SINR is S ≤ a + s⁻ − LSE(b + j⁺ − ln 2, ln σ²), with s⁻ a concave lower
//!   bound on ln(Bob's signal gain) and j⁺ a convex upper bound on ln(Bob's jamming gain);
//!   jointly concave, so the constraint is two exponential cones. UIRS: s⁻ = ln(L²c_r) −
//!   φ̄(x) − φ̄(y) with x ≥ ‖q_r − q_a‖, y ≥ ‖q_r − q_k‖ and φ̄ the tangent of the concave φ
//!   (above it). UCJ: j⁺ = ln c_j − ρℓ − κu with u ≤ ‖q_j − q_k‖ (first order) and ℓ ≤ ln u.
//!   The rate ln(1 + e^S) is convex in S: its tangent at the local point is a global lower
//!   bound, which enters Lemma 2's transform as in the paper's blocks.
//! - **Covertness** per Willie m ≠ k (C7~, E8): a − b ≤ ln(ε g_jm/(L²c_r)) + φ(d_a) + φ(d_m).
//!   UIRS: lower bounds u ≤ d_a, z ≤ d_m (first order, E5) and ln through exponential cones.
//!   UCJ: the jammer leg enters as −φ(d_jm), bounded by the tangent at an upper bound
//!   D ≥ ‖q_j − q_m‖ (a second-order cone).
//! - **Budget** Σ(e^a + e^b) ≤ p_tot and the boxes a ≤ ln p_a^max, b ≤ ln p_j^max as exponential
//!   cones and bounds; a trust region on |Δa|, |Δb| that scales with the positions'.
//!
//! Every bound is restrictive and tight at the local point, so the local point is feasible and
//! a solved step is feasible for the true constraints; the loop still checks each step with the
//! true formulas and keeps it only if the true mAEE does not drop.

use nalgebra::Vector3;

use super::flight::{self, Flight, LENGTH_M};
use super::power;
use crate::settings::SolverSettings;
use crate::conic::{Affine, Program, SolveStats, Var};
use crate::plan::{BlockKind, Slot};
use crate::planner::sca::Failed;
use crate::links::{Judging, SlotGains};
use crate::scene::{Craft, Scene};

/// φ(d) = ρ ln d + κd, the exponent of a path gain c·e^{−φ(d)}, and its derivative.
#[derive(Debug, Clone, Copy)]
pub struct PathExponent {
    pub rho: f64,
    pub kappa: f64,
}

impl PathExponent {
    pub fn of(scene: &Scene) -> PathExponent {
        let p = &scene.radio.propagation;
        PathExponent { rho: p.path_loss_exponent, kappa: p.kappa_per_m }
    }
    pub fn value(&self, d_m: f64) -> f64 {
        self.rho * d_m.ln() + self.kappa * d_m
    }
    pub fn slope(&self, d_m: f64) -> f64 {
        self.rho / d_m + self.kappa
    }
    /// The tangent of the concave φ at d0, as an affine function of d (in 100 m): φ ≤ it.
    pub fn tangent(&self, d0_m: f64, d: impl Into<Affine>) -> Affine {
        (d.into() * LENGTH_M - d0_m) * self.slope(d0_m) + self.value(d0_m)
    }
}

/// ln(1 + e^s), without overflow.
pub fn softplus(s: f64) -> f64 {
    if s > 30.0 {
        s + (-s).exp().ln_1p()
    } else {
        s.exp().ln_1p()
    }
}

/// d/ds ln(1 + e^s).
pub fn sigmoid(s: f64) -> f64 {
    1.0 / (1.0 + (-s).exp())
}

/// The log-powers of every slot, with the budget, the boxes and the trust region; None in a
/// slot that transmits nothing (p_a = 0, where line of sight leaves no covert power), whose
/// powers stay as they are.
struct LogPowers {
    a: Vec<Option<Var>>,
    b: Vec<Option<Var>>,
}

fn log_powers(prog: &mut Program, scene: &Scene, slots: &[Slot], trust_log: f64) -> LogPowers {
    let (mut a, mut b) = (Vec::with_capacity(slots.len()), Vec::with_capacity(slots.len()));
    let mut spend = Affine::constant(0.0);
    let pw = &scene.power;
    for s in slots {
        if !(s.p_a > 0.0 && s.p_j_hat > 0.0) {
            spend = spend + s.p_a + s.p_j_hat;
            a.push(None);
            b.push(None);
            continue;
        }
        let (ai, bi) = (prog.var(), prog.var());
        for (v, p, max) in [(ai, s.p_a, pw.p_a_max_w), (bi, s.p_j_hat, pw.p_j_max_w)] {
            let lo = p.ln();
            prog.le(v, max.ln().min(lo + trust_log));
            prog.le(lo - trust_log, v);
            // e^v ≤ P, so Σ P ≤ p_tot bounds the true spend.
            let big = prog.var();
            prog.exp_cone(v, 1.0, big);
            spend = spend + big;
        }
        a.push(Some(ai));
        b.push(Some(bi));
    }
    crate::planner::covert_cap::budget_row(prog, scene, spend);
    LogPowers { a, b }
}

/// One slot's bounds: (ln-signal lower bound, ln-jamming upper bound) of Bob's link, and the
/// covertness constraints, for the moving `craft`.
struct SlotBounds {
    ln_signal: Affine,
    /// None where Bob gets no jamming.
    ln_jam: Option<Affine>,
}

/// UIRS moving: s⁻ = ln(L²c_r) − φ̄(x) − φ̄(y); covertness through u ≤ d_a, z ≤ d_m.
/// `leakage`: the step's [`flight::uirs_step_leakage`]; u, z shifted by the judging's margin
/// and g_jm at its worst over it.
fn uirs_bounds(prog: &mut Program, scene: &Scene, solver: &SolverSettings, s: &Slot, gains: &SlotGains, (q, q_lo): (&[Affine; 3], &Vector3<f64>), a_minus_b: Affine, willies: &[usize], leakage: &[f64]) -> SlotBounds {
    let phi = PathExponent::of(scene);
    let c_r = scene.radio.propagation.cascaded_constant();
    let l2 = scene.irs.max_array_gain();
    let (q_a, q_k) = (scene.ap, scene.ues[s.ue]);
    let x = prog.var();
    let y = prog.var();
    prog.soc(x, flight::offset_scaled(q, &q_a));
    prog.soc(y, flight::offset_scaled(q, &q_k));
    let ln_signal = Affine::constant((l2 * c_r).ln()) - phi.tangent((q_lo - q_a).norm(), x) - phi.tangent((q_lo - q_k).norm(), y);
    let margin = gains.judging.margin_m;
    let (u, ln_u) = flight::lower_distance(prog, q, q_lo, &q_a, margin);
    let tighten = (1.0 - solver.covert_slack).ln();
    for &m in willies {
        let (z, ln_z) = flight::lower_distance(prog, q, q_lo, &scene.ues[m], margin);
        let c = (scene.epsilon * gains.willie_gains(m).1 / (leakage[m] * c_r)).ln() + tighten;
        // φ(u) + φ(z) with u, z in 100 m: ρ(ln u + ln z + 2 ln 100) + 100κ(u + z).
        let phis = (ln_u + ln_z + 2.0 * LENGTH_M.ln()) * phi.rho + (u + z) * (phi.kappa * LENGTH_M);
        prog.le(a_minus_b.clone(), phis + c);
    }
    // Bob in a building's shadow from the UCJ is not jammed: no jamming term.
    SlotBounds { ln_signal, ln_jam: (gains.jam[s.ue] > 0.0).then(|| Affine::constant(gains.jam[s.ue].ln())) }
}

/// UCJ moving: j⁺ = ln c_j − ρℓ − κu, u ≤ d_jk; covertness through D ≥ d_jm and φ̄(D + R),
/// R the judging's margin (the worst jamming), |h̃_arm|² and the leakage at their worst.
fn ucj_bounds(prog: &mut Program, scene: &Scene, solver: &SolverSettings, s: &Slot, gains: &SlotGains, q: &[Affine; 3], q_lo: &Vector3<f64>, a_minus_b: Affine, willies: &[usize]) -> SlotBounds {
    let phi = PathExponent::of(scene);
    let c_j = scene.radio.propagation.direct_constant();
    let q_k = scene.ues[s.ue];
    let (u, ln_u) = flight::lower_distance(prog, q, q_lo, &q_k, 0.0);
    let ln_jam = Affine::constant(c_j.ln()) - (ln_u + LENGTH_M.ln()) * phi.rho - u * (phi.kappa * LENGTH_M);
    let tighten = (1.0 - solver.covert_slack).ln();
    for &m in willies {
        let q_m = scene.ues[m];
        let d = prog.var();
        prog.soc(d, flight::offset_scaled(q, &q_m));
        let margin = gains.judging.margin_m;
        let c = (scene.epsilon * c_j / (gains.leakage(scene, m) * gains.willie_gains(m).0)).ln() + tighten;
        prog.le(a_minus_b.clone(), Affine::constant(c) - phi.tangent((q_lo - q_m).norm() + margin, Affine::from(d) + margin / LENGTH_M));
    }
    SlotBounds { ln_signal: Affine::constant((gains.cascaded[s.ue] * gains.array[s.ue]).ln()), ln_jam: Some(ln_jam) }
}

/// One convex step of the joint block of `craft` at the local point `slots`: the candidate
/// slots (trajectory, powers, phases), unchecked.
pub fn step(scene: &Scene, solver: &SolverSettings, slots: &[Slot], craft: Craft, trust_m: f64) -> Result<(Vec<Slot>, SolveStats), Failed> {
    let mut prog = Program::new();
    let flight: Flight = flight::flight(&mut prog, scene, solver, slots, craft, trust_m);
    let trust_log = solver.trust_log_power * trust_m / solver.trust_initial_m;
    let powers = log_powers(&mut prog, scene, slots, trust_log);
    let nats_to_mbps = scene.radio.bandwidth_hz / 1e6 / std::f64::consts::LN_2;
    let ln_noise = scene.radio.noise_w.ln();
    let mut rate = Vec::with_capacity(slots.len());
    let n = slots.len();
    for (i, s) in slots.iter().enumerate() {
        let gains = SlotGains::with_phases(scene, &s.q_r(), &s.q_j(), &s.irs_phases, Judging::planned(scene, solver));
        let q = flight.q(i);
        let interior = i > 0 && i < n - 1;
        // The pinned ends keep their rows as the paper's blocks never did (they are constants);
        // with buildings they get none.
        let sight = if interior || scene.buildings.is_empty() { flight::sight(&mut prog, scene, s, &gains, &flight, i, craft) } else { flight::Sight { rate: gains.cascaded[s.ue] > 0.0, willies: Vec::new() } };
        // A slot that transmits nothing, or whose Bob no path reaches, carries no rate.
        let (Some(a), Some(b), true) = (powers.a[i], powers.b[i], sight.rate) else {
            rate.push((Affine::constant(0.0), 0.0));
            continue;
        };
        let bounds = match craft {
            Craft::Uirs => uirs_bounds(&mut prog, scene, solver, s, &gains, (&q, &flight.q_lo[i]), a - b, &sight.willies, &flight::uirs_step_leakage(scene, s, &gains, trust_m)),
            Craft::Ucj => ucj_bounds(&mut prog, scene, solver, s, &gains, &q, &flight.q_lo[i], a - b, &sight.willies),
        };
        // S ≤ a + s⁻ − LSE(b + j⁺ − ln 2, ln σ²): e^{S−a−s⁻+b+j⁺−ln 2} + e^{S−a−s⁻+ln σ²} ≤ 1.
        let big_s = prog.var();
        let head = Affine::from(big_s) - a - bounds.ln_signal;
        // (Variables in the order they always had: a plan is bit for bit the same without
        // buildings.)
        let e_jam = bounds.ln_jam.as_ref().map(|_| prog.var());
        let e_noise = prog.var();
        match (bounds.ln_jam, e_jam) {
            (Some(ln_jam), Some(e_jam)) => {
                prog.exp_cone(head.clone() + b + ln_jam - std::f64::consts::LN_2, 1.0, e_jam);
                prog.exp_cone(head + ln_noise, 1.0, e_noise);
                prog.le(e_jam + e_noise, 1.0);
            }
            _ => {
                prog.exp_cone(head + ln_noise, 1.0, e_noise);
                prog.le(e_noise, 1.0);
            }
        }
        // The rate's tangent in S at the local point's true SINR (a global lower bound).
        let s0 = gains.bob(scene, s.ue, s.p_a, s.p_j_hat);
        let s0 = (s0.signal_w / (0.5 * s0.jam_peak_w + s0.noise_w)).ln();
        let f_lo = nats_to_mbps * softplus(s0);
        let f_lb = (Affine::from(big_s) - s0) * (nats_to_mbps * sigmoid(s0)) + f_lo;
        rate.push((f_lb, f_lo));
    }
    flight::max_min_efficiency(&mut prog, scene, slots, craft, &flight, rate);
    let sol = prog
        .solve(&solver.step_limits())
        .map_err(|e| Failed::solve(BlockKind::trajectory(craft), e))?;
    let moved = flight::with_trajectory(scene, slots, craft, &flight, &sol);
    let p: Vec<(f64, f64)> = (0..slots.len())
        .map(|i| match (powers.a[i], powers.b[i]) {
            (Some(a), Some(b)) => (sol.get(a).min(scene.power.p_a_max_w.ln()).exp(), sol.get(b).min(scene.power.p_j_max_w.ln()).exp()),
            _ => (slots[i].p_a, slots[i].p_j_hat),
        })
        .collect();
    let out = power::with_powers(scene, &moved, &p);
    Ok((out, sol.stats()))
}
