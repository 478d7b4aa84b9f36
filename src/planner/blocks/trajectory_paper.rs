//! Sub-problems IV and V in the paper's form: the UCJ's and the UIRS's trajectory with the
//! powers held fixed, (P4.2) for Algorithm 2 and (P5.2) for Algorithm 3, on the shared
//! [flight constraints](super::flight). They differ in how Bob's rate and the Willies'
//! covertness depend on the moving UAV:
//! - UCJ: w ≥ d^-ρ e^{-κd} with d ≤ ‖q_j − q_k‖ linearised (p41_cond1, p41_cst2_cvx); the rate is
//!   convex in w, so its tangent is a global lower bound; covertness ζ* ≥ 1 − ε is exactly a
//!   ball around each Willie (g_jm decreases with distance), a second-order cone.
//! - UIRS: x ≥ ‖q_r − q_a‖, y ≥ ‖q_r − q_k‖ and Lemma 3's tangent of Υ(x, y); covertness needs
//!   lower bounds u ≤ ‖q_r − q_a‖, z_m ≤ ‖q_r − q_m‖ (E5), first-order at the local point.
//!
//! Every approximation is restrictive, so a solved step is feasible for the original
//! constraints; the step is still checked with the true formulas by the SCA loop.

use nalgebra::Vector3;

use super::flight::{self, Sight};
use super::flight::{
    distance_for_gain, flight, lower_distance, max_min_efficiency, offset_scaled, with_trajectory, LENGTH_M,
};
use crate::conic::{Affine, Program, SolveStats};
use crate::links::SlotGains;
use crate::plan::{BlockKind, Slot};
use crate::planner::covert_cap::judged_gains;
use crate::planner::drift;
use crate::planner::sca::Failed;
use crate::scene::{Craft, Scene};
use crate::settings::SolverSettings;

/// One step of the paper's (P4.2)/(P5.2) at the local point, powers fixed.
pub fn step(
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    craft: Craft,
    trust_m: f64,
) -> Result<(Vec<Slot>, SolveStats), Failed> {
    let mut prog = Program::new();
    let flight = flight(&mut prog, scene, solver, slots, craft, trust_m);
    let nats_to_mbps = scene.radio.bandwidth_hz / 1e6 / std::f64::consts::LN_2;
    let n = slots.len();
    let mut rate = Vec::with_capacity(n);
    for (i, s) in slots.iter().enumerate() {
        let gains = judged_gains(scene, solver, slots, i, &s.irs_phases);
        let interior = i > 0 && i < n - 1;
        let sight = if interior {
            flight::sight(&mut prog, scene, s, &gains, &flight, i, craft)
        } else {
            Sight { rate: gains.cascaded[s.ue] > 0.0, willies: Vec::new() }
        };
        if !sight.rate {
            rate.push((Affine::constant(0.0), 0.0));
            continue;
        }
        let at = SlotPoint {
            slot: s,
            gains: &gains,
            q_lo: flight.q_lo[i],
            q: flight.q(i),
            willies: sight.willies,
            nats_to_mbps,
            reach_m: flight::step_reach_m(trust_m),
            eta: drift::of_slot(scene, solver, slots, i),
        };
        rate.push(match craft {
            Craft::Ucj => ucj_link(scene, solver, &mut prog, &at),
            Craft::Uirs => {
                uirs_link(scene, solver, &mut prog, &at, &flight::uirs_step_leakage(scene, s, &gains, trust_m))
            }
        });
    }
    max_min_efficiency(&mut prog, scene, slots, craft, &flight, rate, solver.objective_over);
    let sol = prog.solve(&solver.step_limits()).map_err(|e| Failed::solve(BlockKind::trajectory(craft), e))?;
    let out = with_trajectory(scene, slots, craft, &flight, &sol);
    Ok((out, sol.stats()))
}

/// One slot as the link models see it: the slot's data, the moving UAV's local point and its
/// position as affine expressions of the program's variables.
struct SlotPoint<'a> {
    slot: &'a Slot,
    gains: &'a SlotGains,
    q_lo: Vector3<f64>,
    q: [Affine; 3],
    /// The Willies whose covertness rows the slot needs ([`flight::sight`]; none in the pinned
    /// slots 1 and N, whose covertness is a constant).
    willies: Vec<usize>,
    nats_to_mbps: f64,
    /// How far the step may carry the moving UAV ([`flight::step_reach_m`]).
    reach_m: f64,
    /// Bob's drift factor at the local point ([`drift::factor`]).
    eta: f64,
}

/// UCJ: w ≥ d^-ρ e^{-κd}, d ≤ linearised ‖q_j − q_k‖, the rate's tangent in w; and each Willie
/// inside the ball where its jamming keeps ζ* ≥ 1 − ε. Returns (f_lb, f at the local point).
fn ucj_link(scene: &Scene, solver: &SolverSettings, prog: &mut Program, at: &SlotPoint<'_>) -> (Affine, f64) {
    let SlotPoint { slot: s, gains, q_lo, q, willies, nats_to_mbps, reach_m, eta } = at;
    let (q_lo, nats_to_mbps, reach_m) = (*q_lo, *nats_to_mbps, *reach_m);
    // Rows that cannot bind anywhere in the reach stay out (with many Willies).
    let screen = flight::screens_rows(scene);
    let prop = &scene.radio.propagation;
    let (rho, kappa) = (prop.path_loss_exponent, prop.kappa_per_m);
    let c_j = prop.direct_constant();
    let noise = scene.radio.noise_w;
    let q_k = scene.ues[s.ue];
    let d_lo = (q_lo - q_k).norm();
    let w_lo = d_lo.powf(-rho) * (-kappa * d_lo).exp();
    // R(w) = A ln(1 + B/(Cw + 1)), convex decreasing in w.
    let a = nats_to_mbps;
    let b = s.p_a * gains.cascaded[s.ue] * gains.array[s.ue] * eta / noise;
    let c = s.p_j_hat * c_j / (2.0 * noise);
    let r_lo = a * (b / (c * w_lo + 1.0)).ln_1p();
    let slope = -a * b * c / ((c * w_lo + 1.0) * (c * w_lo + 1.0 + b));
    // Bob in a building's shadow from the UCJ is not jammed, and [`flight::sight`] keeps him
    // so: his rate is the unjammed one, a constant.
    let (f_lb, r_lo) = if gains.jam[s.ue] > 0.0 {
        let omega = prog.var(); // w / w_lo
        let ln_omega = prog.var();
        prog.log_le(ln_omega, omega);
        // (p41_cst2_cvx), first order at the local point (E14).
        let (dist, ln_dist) = lower_distance(prog, q, &q_lo, &q_k, 0.0);
        // (p41_cond1): ln w + ρ ln d + κ d ≥ 0.
        prog.nonneg(ln_omega + w_lo.ln() + (ln_dist + LENGTH_M.ln()) * rho + Affine::from(dist) * (kappa * LENGTH_M));
        ((Affine::from(omega) - 1.0) * (slope * w_lo) + r_lo, r_lo)
    } else {
        let unjammed = a * b.ln_1p();
        (Affine::constant(unjammed), unjammed)
    };

    {
        let shift = gains.judging.step_shift_m();
        for &m in willies {
            // (p4_cond2): g_jm ≥ τ = p_a A_m |h̃_arm|² / (ε p̂_j)  ⇔  ‖q_j − q_m‖ ≤ d_max(τ),
            // A_m = L² (C7~) or the exact leakage of the slot's phases (the UIRS does not
            // move), |h̃_arm|² and A_m at their worst over the margin, and the ball shrunk by
            // the step shift (the worst jamming over the ball is at d + margin).
            // Over the slot's mean, g_jm's mean bound is g_jm(d) less its shortfall.
            let tau = s.p_a * gains.leakage(scene, m) * gains.willie_gains(m).0 / (scene.epsilon * s.p_j_hat)
                * gains.step_excess(m).1.exp();
            let d_max = distance_for_gain(c_j, rho, kappa, tau) * (1.0 - solver.margins.linear) - shift;
            // Inside the ball wherever the step can go: the row cannot bind.
            if screen && ((q_lo - *scene.listener(m)).norm() + reach_m) * (1.0 + flight::IDLE_ROW_SLACK) <= d_max {
                continue;
            }
            prog.soc(d_max / LENGTH_M, offset_scaled(q, scene.listener(m)));
        }
    }
    (f_lb, r_lo)
}

/// UIRS: x ≥ ‖q_r − q_a‖, y ≥ ‖q_r − q_k‖ and Lemma 3's tangent of Υ; each Willie's
/// covertness through lower bounds of the two distances (E5).
/// `leakage`: the step's [`flight::uirs_step_leakage`].
fn uirs_link(
    scene: &Scene,
    solver: &SolverSettings,
    prog: &mut Program,
    at: &SlotPoint<'_>,
    leakage: &[f64],
) -> (Affine, f64) {
    let SlotPoint { slot: s, gains, q_lo, q, willies, nats_to_mbps, reach_m, eta } = at;
    let (q_lo, nats_to_mbps, reach_m) = (*q_lo, *nats_to_mbps, *reach_m);
    // Rows that cannot bind anywhere in the reach stay out (with many Willies).
    let screen = flight::screens_rows(scene);
    let prop = &scene.radio.propagation;
    let (rho, kappa) = (prop.path_loss_exponent, prop.kappa_per_m);
    let c_r = prop.cascaded_constant();
    let l2 = scene.irs.aligned_gain();
    let q_a = scene.ap;
    let q_k = scene.ues[s.ue];
    let (x_lo, y_lo) = ((q_lo - q_a).norm(), (q_lo - q_k).norm());
    // Υ(x, y) = ln(1 + a e^{-κ(x+y)} / (xy)^ρ), a = p_a L² c_r / (p̂ g_jk/2 + σ²).
    let a = eta * s.p_a * l2 * c_r / (0.5 * s.p_j_hat * gains.jam[s.ue] + scene.radio.noise_w);
    let big_g = a * (-kappa * (x_lo + y_lo)).exp() / (x_lo * y_lo).powf(rho);
    let ups_lo = big_g.ln_1p();
    let dx = -big_g * (kappa + rho / x_lo) / (1.0 + big_g);
    let dy = -big_g * (kappa + rho / y_lo) / (1.0 + big_g);
    let x = prog.var();
    let y = prog.var();
    // (P51_cond4), (P51_cond5): x ≥ ‖q_r − q_a‖, y ≥ ‖q_r − q_k‖ (in 100 m).
    prog.soc(x, offset_scaled(q, &q_a));
    prog.soc(y, offset_scaled(q, &q_k));
    // Lemma 3: Υ ≥ Υ(lo) + ∂xΥ (x − x_lo) + ∂yΥ (y − y_lo).
    let f_lb =
        ((Affine::from(x) * LENGTH_M - x_lo) * dx + (Affine::from(y) * LENGTH_M - y_lo) * dy + ups_lo) * nats_to_mbps;

    if !willies.is_empty() {
        // u ≤ ‖q_r − q_a‖ − R and z_m ≤ ‖q_r − q_m‖ − R, first order (E5), R the judging's
        // step shift: the cascaded gain at its worst over the ball (over the slot's mean, no
        // shift and the mean's excess on the right).
        let shift = gains.judging.step_shift_m();
        let (u, ln_u) = lower_distance(prog, q, &q_lo, &q_a, shift);
        // φ at the least distances the step can reach (u and z at their smallest).
        let phi = scene.radio.propagation.path_exponent();
        let nearest =
            |c: &Vector3<f64>| Some((q_lo - c).norm() - reach_m - shift).filter(|d| *d > 0.0).map(|d| phi.value(d));
        let phi_a = nearest(&q_a);
        for &m in willies {
            // (P51_cond3) with E5/E8: ρ(ln u + ln z) + κ(u + z) ≥ ln(p_a A_m c_r / (ε p̂ g_jm)),
            // g_jm at its worst over the margin (the UCJ does not move).
            let rhs = (s.p_a * leakage[m] * c_r / (scene.epsilon * s.p_j_hat * gains.willie_gains(m).1)).ln()
                + solver.margins.linear
                + gains.step_excess(m).0;
            if screen
                && phi_a.zip(nearest(scene.listener(m))).is_some_and(|(pa, pm)| rhs + flight::IDLE_ROW_SLACK <= pa + pm)
            {
                continue;
            }
            let (z, ln_z) = lower_distance(prog, q, &q_lo, scene.listener(m), shift);
            let lhs = (ln_u + ln_z + 2.0 * LENGTH_M.ln()) * rho + (u + z) * (kappa * LENGTH_M);
            prog.le(rhs, lhs);
        }
    }
    (f_lb, ups_lo * nats_to_mbps)
}
