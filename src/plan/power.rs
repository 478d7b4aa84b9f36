//! Sub-problem II, power allocation, in its exact form (DESIGN "Useful facts").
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
use super::conic::{Affine, Program};
use super::{Block, Outcome, PlanError, Slot};
use crate::links::SlotGains;
use crate::scene::Scene;

/// Proposes new (p_a, p̂_j) for every slot with schedule, positions and phases fixed.
pub fn optimise(scene: &Scene, slots: &[Slot]) -> Result<(Vec<Slot>, Outcome), PlanError> {
    let n = slots.len();
    let k = scene.ues.len();
    let noise = scene.radio.noise_w;
    let budget = scene.power.p_total_w;
    // Per slot: cap, β, M, the p̂ bound, A_n (Mb/s per 100 W and per nat).
    struct Coef {
        cap: f64,
        beta: f64,
        m: f64,
        x_max: f64,
        x_ref: f64,
        a: f64,
    }
    let x_mean = budget / (2.0 * n as f64);
    let mut coefs = Vec::with_capacity(n);
    for (i, s) in slots.iter().enumerate() {
        let gains = SlotGains::with_phases(scene, &s.q_r(), &s.q_j(), &s.irs_phases);
        let cap = gains.covert_cap(scene, s.ue);
        let signal_gain = gains.cascaded[s.ue] * gains.array[s.ue];
        let jam_gain = gains.jam[s.ue];
        if !(cap > 0.0) || !(signal_gain > 0.0) || !(jam_gain > 0.0) {
            return Err(PlanError::Block { block: Block::Power, slot: i, problem: format!("degenerate gains (cap {cap:e}, G {signal_gain:e}, g {jam_gain:e})") });
        }
        // With no Willie (cap = ∞) only p_a's own limit binds; p̂_j then only hurts Bob.
        let cap = cap.min(1e12);
        let x_max = scene.power.p_j_max_w.min(scene.power.p_a_max_w / cap);
        let beta = jam_gain / (2.0 * noise);
        let power_100w = super::slot_power(scene, s) / 100.0;
        coefs.push(Coef {
            cap,
            beta,
            m: 2.0 * cap * signal_gain / jam_gain,
            x_max,
            x_ref: x_mean.min(x_max),
            a: scene.radio.bandwidth_hz / 1e6 / std::f64::consts::LN_2 / power_100w / n as f64,
        });
    }

    let mut prog = Program::new();
    let t = prog.var();
    let mut spend = Affine::constant(0.0);
    let mut per_ue: Vec<Affine> = vec![Affine::constant(0.0); k];
    let mut x_vars = Vec::with_capacity(n);
    for (i, c) in coefs.iter().enumerate() {
        let x = prog.var(); // p̂ / x_ref
        let ell = prog.var(); // ≤ ln(β p̂ + 1) − ln(β x_ref)
        let e_neg = prog.var(); // ≥ e^{−ℓ}
        let e_pos = prog.var(); // ≥ e^{r}
        let r = prog.var(); // ≤ ln(1 + s)
        let x_ref = c.x_ref;
        prog.nonneg(x.into());
        prog.le(x, c.x_max / x_ref);
        spend = spend + x * ((1.0 + c.cap) * x_ref);
        let delta = 1.0 / (c.beta * x_ref);
        prog.log_le(ell, x + delta);
        prog.exp_cone(-Affine::from(ell), 1.0, e_neg);
        prog.exp_cone(r, 1.0, e_pos);
        prog.le(e_pos + e_neg * (c.m * delta), 1.0 + c.m);
        per_ue[slots[i].ue] = per_ue[slots[i].ue].clone() + r * c.a;
        x_vars.push(x);
    }
    prog.le(spend, budget);
    let served: Vec<usize> = (0..k).filter(|&b| slots.iter().any(|s| s.ue == b)).collect();
    for &b in &served {
        prog.le(t, per_ue[b].clone());
    }
    // Max-min, ties broken toward the sum so slots of non-binding UEs still get sensible power.
    let mut objective = Affine::from(t);
    for &b in &served {
        objective = objective + per_ue[b].clone() * (1e-3 / served.len() as f64);
    }
    prog.maximize(objective);
    let sol = prog.solve().map_err(|e| PlanError::Block { block: Block::Power, slot: 0, problem: e.to_string() })?;

    let mut out = slots.to_vec();
    let mut spent = 0.0;
    for (i, c) in coefs.iter().enumerate() {
        let x = (sol.get(x_vars[i]) * c.x_ref).clamp(0.0, c.x_max);
        out[i].p_j_hat = x;
        out[i].p_a = c.cap * x * (1.0 - 1e-9);
        spent += out[i].p_a + x;
    }
    // Solver tolerance can overspend the budget by a hair: scale back (restrictive).
    if spent > budget {
        let f = budget / spent * (1.0 - 1e-12);
        for s in &mut out {
            s.p_a *= f;
            s.p_j_hat *= f;
        }
    }
    Ok((out, Outcome { solver_s: sol.solver_s, solves: 1, ..Outcome::default() }))
}
