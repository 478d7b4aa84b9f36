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
use crate::conic::{Affine, Program, Solution, SolveStats, Var};
use crate::links::SlotGains;
use crate::model::thz::PathExponent;
use crate::plan::{BlockKind, Slot};
use crate::planner::covert_cap::judged_gains;
use crate::planner::drift;
use crate::planner::sca::Failed;
use crate::scene::{Craft, Scene};
use crate::settings::SolverSettings;

/// The tangent of the concave φ at d0, as an affine function of d (in 100 m): φ ≤ it.
pub fn tangent(phi: &PathExponent, d0_m: f64, d: impl Into<Affine>) -> Affine {
    (d.into() * LENGTH_M - d0_m) * phi.slope(d0_m) + phi.value(d0_m)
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
    /// The largest a − b the boxes and the trust region allow (where the slot has both).
    ratio_max: Vec<f64>,
}

fn log_powers(prog: &mut Program, scene: &Scene, slots: &[Slot], trust_log: f64) -> LogPowers {
    let (mut a, mut b) = (Vec::with_capacity(slots.len()), Vec::with_capacity(slots.len()));
    let mut ratio_max = Vec::with_capacity(slots.len());
    let mut spend = Affine::constant(0.0);
    let pw = &scene.power;
    for s in slots {
        if !(s.p_a > 0.0 && s.p_j_hat > 0.0) {
            spend = spend + s.p_a + s.p_j_hat;
            a.push(None);
            b.push(None);
            ratio_max.push(f64::NAN);
            continue;
        }
        let (ai, bi) = (prog.var(), prog.var());
        let mut range = [(0.0, 0.0); 2];
        for (k, (v, p, max)) in [(ai, s.p_a, pw.p_a_max_w), (bi, s.p_j_hat, pw.p_j_max_w)].into_iter().enumerate() {
            let lo = p.ln();
            range[k] = (lo - trust_log, max.ln().min(lo + trust_log));
            prog.le(v, range[k].1);
            prog.le(range[k].0, v);
            // e^v ≤ P, so Σ P ≤ p_tot bounds the true spend.
            let big = prog.var();
            prog.exp_cone(v, 1.0, big);
            spend = spend + big;
        }
        a.push(Some(ai));
        b.push(Some(bi));
        ratio_max.push(range[0].1 - range[1].0);
    }
    crate::planner::covert_cap::budget_row(prog, scene, spend);
    LogPowers { a, b, ratio_max }
}

/// One slot's bounds: (ln-signal lower bound, ln-jamming upper bound) of Bob's link, and the
/// covertness constraints, for the moving `craft`.
struct SlotBounds {
    ln_signal: Affine,
    /// None where Bob gets no jamming.
    ln_jam: Option<Affine>,
}

/// The first program of a step takes this many of a slot's rows, those nearest binding at
/// the local point; each later one adds the left-out rows that the last solution broke or
/// left within [`ACTIVE_MARGIN_NATS`] of binding.
pub const ACTIVE_FIRST: usize = 8;
pub const ACTIVE_MARGIN_NATS: f64 = 0.05;

/// Solves of one step at most before every row that can bind goes in.
const ACTIVE_ROUNDS: usize = 4;

/// A covertness row a − b ≤ B_m(q) left out of a program, to be checked at its solution.
#[derive(Debug, Clone, Copy)]
struct Unchecked {
    slot: usize,
    willie: usize,
    /// The row's constant, and for the UCJ the tangent's point d0 + R (m).
    c: f64,
    d0: f64,
}

/// What a slot's covertness rows need: the log-power ratio a − b with its largest value in
/// the step (the boxes and the trust region), the Willies that may hear, how far the step may
/// carry the moving UAV ([`flight::step_reach_m`]), and which rows go in.
struct CovertRows<'a> {
    slot: usize,
    ratio: Affine,
    ratio_max: f64,
    willies: &'a [usize],
    reach_m: f64,
    /// None: every row. Otherwise the active set: the rows near binding and those forced in
    /// (a solution broke them).
    active: Option<(&'a [usize], usize)>,
}

impl CovertRows<'_> {
    /// Which of the slot's rows a − b ≤ B_m(q) go in, from each row's bound at the local
    /// point and at its least (None where it cannot be had) and most over the reach. Wherever
    /// the program is feasible, a − b lies below the boxes' `ratio_max` and below every kept
    /// row's bound, hence below the least of the rows' largest bounds (whose own row is
    /// kept); a row whose least bound is above that, with [`flight::IDLE_ROW_SLACK`] to
    /// spare, holds wherever the others do and never goes in. Returns, per row, whether it
    /// goes in and whether it could bind.
    fn choose(&self, bounds: &[RowBounds]) -> Vec<(bool, bool)> {
        let Some((forced, first)) = self.active else {
            return vec![(true, true); bounds.len()];
        };
        let ceiling = bounds.iter().map(|b| b.most).fold(self.ratio_max, f64::min);
        let mut nearest: Vec<f64> = bounds.iter().map(|b| b.here).collect();
        nearest.sort_by(f64::total_cmp);
        let near = nearest.get(first - 1).copied().unwrap_or(f64::INFINITY);
        bounds
            .iter()
            .zip(self.willies)
            .map(|(b, m)| {
                let can_bind = !b.least.is_some_and(|l| ceiling + flight::IDLE_ROW_SLACK <= l);
                (can_bind && (b.here <= near || forced.contains(m)), can_bind)
            })
            .collect()
    }
}

/// A row's bound B_m at the local point, and at its least and most over the step's reach.
struct RowBounds {
    here: f64,
    least: Option<f64>,
    most: f64,
}

/// The rows of a slot that could bind but were left out.
type LeftOut = Vec<Unchecked>;

/// UIRS moving: s⁻ = ln(L²c_r) − φ̄(x) − φ̄(y); covertness through u ≤ d_a, z ≤ d_m.
/// `leakage`: the step's [`flight::uirs_step_leakage`]; u, z shifted by the judging's step
/// shift (over the slot's mean, 0 and the mean's excess in c) and g_jm at its worst.
#[allow(clippy::too_many_arguments)]
fn uirs_bounds(
    prog: &mut Program,
    scene: &Scene,
    solver: &SolverSettings,
    s: &Slot,
    gains: &SlotGains,
    (q, q_lo): (&[Affine; 3], &Vector3<f64>),
    rows: &CovertRows<'_>,
    leakage: &[f64],
) -> (SlotBounds, LeftOut) {
    let phi = scene.radio.propagation.path_exponent();
    let c_r = scene.radio.propagation.cascaded_constant();
    let l2 = scene.irs.aligned_gain();
    let (q_a, q_k) = (scene.ap, scene.ues[s.ue]);
    let x = prog.var();
    let y = prog.var();
    prog.soc(x, flight::offset_scaled(q, &q_a));
    prog.soc(y, flight::offset_scaled(q, &q_k));
    let ln_signal = Affine::constant((l2 * c_r).ln())
        - tangent(&phi, (q_lo - q_a).norm(), x)
        - tangent(&phi, (q_lo - q_k).norm(), y);
    let shift = gains.judging.step_shift_m();
    let (u, ln_u) = flight::lower_distance(prog, q, q_lo, &q_a, shift);
    let tighten = (1.0 - solver.margins.covert_slack).ln();
    let c: Vec<f64> = rows
        .willies
        .iter()
        .map(|&m| {
            (scene.epsilon * gains.willie_gains(m).1 / (leakage[m] * c_r)).ln() + tighten - gains.step_excess(m).0
        })
        .collect();
    // φ(u) + φ(z) + c: u and z at the local point and at their smallest and largest.
    let phi_at = |d: f64| (d > 0.0).then(|| phi.value(d));
    let span = |g: &Vector3<f64>| {
        let d = (q_lo - g).norm() - shift;
        (
            phi_at(d).unwrap_or(f64::NEG_INFINITY),
            phi_at(d - rows.reach_m),
            phi_at(d + rows.reach_m).unwrap_or(f64::NEG_INFINITY),
        )
    };
    let (a_here, a_least, a_most) = span(&q_a);
    let bounds: Vec<RowBounds> = rows
        .willies
        .iter()
        .zip(&c)
        .map(|(&m, c)| {
            let (here, least, most) = span(scene.listener(m));
            RowBounds {
                here: a_here + here + c,
                least: a_least.zip(least).map(|(x, y)| x + y + c),
                most: a_most + most + c,
            }
        })
        .collect();
    let mut left_out = Vec::new();
    for ((&m, c), (put, can_bind)) in rows.willies.iter().zip(c).zip(rows.choose(&bounds)) {
        if !put {
            if can_bind {
                left_out.push(Unchecked { slot: rows.slot, willie: m, c, d0: 0.0 });
            }
            continue;
        }
        let (z, ln_z) = flight::lower_distance(prog, q, q_lo, scene.listener(m), shift);
        // φ(u) + φ(z) with u, z in 100 m: ρ(ln u + ln z + 2 ln 100) + 100κ(u + z).
        let phis = (ln_u + ln_z + 2.0 * LENGTH_M.ln()) * phi.rho + (u + z) * (phi.kappa * LENGTH_M);
        prog.le(rows.ratio.clone(), phis + c);
    }
    // Bob in a building's shadow from the UCJ is not jammed: no jamming term.
    (
        SlotBounds { ln_signal, ln_jam: (gains.jam[s.ue] > 0.0).then(|| Affine::constant(gains.jam[s.ue].ln())) },
        left_out,
    )
}

/// UCJ moving: j⁺ = ln c_j − ρℓ − κu, u ≤ d_jk; covertness through D ≥ d_jm and φ̄(D + R),
/// R the judging's step shift (the worst jamming over the ball; over the slot's mean, 0 and
/// the mean's shortfall in c), |h̃_arm|² and the leakage at their worst.
#[allow(clippy::too_many_arguments)]
fn ucj_bounds(
    prog: &mut Program,
    scene: &Scene,
    solver: &SolverSettings,
    s: &Slot,
    gains: &SlotGains,
    q: &[Affine; 3],
    q_lo: &Vector3<f64>,
    rows: &CovertRows<'_>,
) -> (SlotBounds, LeftOut) {
    let phi = scene.radio.propagation.path_exponent();
    let c_j = scene.radio.propagation.direct_constant();
    let q_k = scene.ues[s.ue];
    let (u, ln_u) = flight::lower_distance(prog, q, q_lo, &q_k, 0.0);
    let ln_jam = Affine::constant(c_j.ln()) - (ln_u + LENGTH_M.ln()) * phi.rho - u * (phi.kappa * LENGTH_M);
    let tighten = (1.0 - solver.margins.covert_slack).ln();
    let shift = gains.judging.step_shift_m();
    // Each row's c and the tangent's point d0 + R; the bound c − φ̄(D + R) at the local point
    // and over the reach, D at its largest and smallest.
    let rows_at: Vec<(f64, f64)> = rows
        .willies
        .iter()
        .map(|&m| {
            (
                (scene.epsilon * c_j / (gains.leakage(scene, m) * gains.willie_gains(m).0)).ln() + tighten
                    - gains.step_excess(m).1,
                (q_lo - *scene.listener(m)).norm() + shift,
            )
        })
        .collect();
    let bounds: Vec<RowBounds> = rows_at
        .iter()
        .map(|&(c, d0)| {
            let here = c - phi.value(d0);
            RowBounds {
                here,
                least: Some(here - phi.slope(d0) * rows.reach_m),
                most: here + phi.slope(d0) * rows.reach_m.min(d0 - shift),
            }
        })
        .collect();
    let mut left_out = Vec::new();
    for ((&m, (c, d0)), (put, can_bind)) in rows.willies.iter().zip(rows_at).zip(rows.choose(&bounds)) {
        if !put {
            if can_bind {
                left_out.push(Unchecked { slot: rows.slot, willie: m, c, d0 });
            }
            continue;
        }
        let d = prog.var();
        prog.soc(d, flight::offset_scaled(q, scene.listener(m)));
        prog.le(rows.ratio.clone(), Affine::constant(c) - tangent(&phi, d0, Affine::from(d) + shift / LENGTH_M));
    }
    // Bob in a building's shadow from the UCJ is not jammed (and [`flight::sight`] keeps him
    // so): no jamming term, as the true rate at the local point has none. With one, the
    // program's rate at the local point would lie below the tangent's zero and the rate's
    // hypograph (f_lb ≥ 0) would leave no point at all.
    (
        SlotBounds {
            ln_signal: Affine::constant((gains.cascaded[s.ue] * gains.array[s.ue]).ln()),
            ln_jam: (gains.jam[s.ue] > 0.0).then_some(ln_jam),
        },
        left_out,
    )
}

/// A row left out of the program at its solution: its bound less a − b (nats, negative where
/// broken), a − b = `ratio`; u, z and D at the values the solution allows them (the program's
/// own first-order distances for the UIRS).
fn slack(
    scene: &Scene,
    craft: Craft,
    (flight, sol): (&Flight, &Solution),
    shift: f64,
    ratio: f64,
    row: &Unchecked,
) -> f64 {
    let phi = scene.radio.propagation.path_exponent();
    let q_m = *scene.listener(row.willie);
    let q_lo = &flight.q_lo[row.slot];
    let bound = match craft {
        Craft::Uirs => {
            let lower = |g: &Vector3<f64>| sol.eval(&flight::projected_distance(&flight.q(row.slot), q_lo, g)) - shift;
            let (u, z) = (lower(&scene.ap), lower(&q_m));
            if !(u > 0.0 && z > 0.0) {
                return f64::NEG_INFINITY;
            }
            phi.value(u) + phi.value(z) + row.c
        }
        Craft::Ucj => {
            let d = (flight.solved_position(sol, row.slot) - q_m).norm();
            row.c - tangent(&phi, row.d0, (d + shift) / LENGTH_M).value(&[])
        }
    };
    bound - ratio
}

/// How far a left-out row may be broken at a solution before it goes in (nats; clarabel's
/// own tolerance on the rows that are in).
const ROW_TOLERANCE: f64 = 1e-8;

/// One convex step of the joint block of `craft` at the local point `slots`: the candidate
/// slots (trajectory, powers, phases), unchecked. Slots with more than
/// [`flight::ACTIVE_ROWS_ABOVE`] Willies take their covertness rows as an active set, solved again
/// with the rows a solution breaks until it breaks none; the stats add up every solve.
pub fn step(
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    craft: Craft,
    trust_m: f64,
) -> Result<(Vec<Slot>, SolveStats), Failed> {
    step_with(scene, solver, slots, craft, trust_m, flight::screens_rows(scene).then_some(ACTIVE_FIRST))
}

/// [`step`] with every row in one program whatever the scene's size: the optimum the active
/// set reaches, for tests and benchmarks.
pub fn step_every_row(
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    craft: Craft,
    trust_m: f64,
) -> Result<(Vec<Slot>, SolveStats), Failed> {
    step_with(scene, solver, slots, craft, trust_m, None)
}

/// [`step`] with an active set that starts from the `first` rows of each slot nearest
/// binding, whatever the scene's size (for tests and benchmarks).
pub fn step_active(
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    craft: Craft,
    trust_m: f64,
    first: usize,
) -> Result<(Vec<Slot>, SolveStats), Failed> {
    step_with(scene, solver, slots, craft, trust_m, Some(first.max(1)))
}

fn step_with(
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    craft: Craft,
    trust_m: f64,
    first: Option<usize>,
) -> Result<(Vec<Slot>, SolveStats), Failed> {
    // Per slot, the rows forced in; None: every row that can bind.
    let mut forced: Option<Vec<Vec<usize>>> = first.map(|_| vec![Vec::new(); slots.len()]);
    let mut total = SolveStats::default();
    for round in 1.. {
        let built = build(scene, solver, slots, craft, trust_m, forced.as_deref().zip(first));
        let solved = built.prog.solve(&solver.step_limits());
        let stats = match &solved {
            Ok(sol) => sol.stats(),
            Err(e) => e.stats(),
        };
        total = total.and(&stats);
        let sol = solved.map_err(|e| Failed { stats: total, ..Failed::solve(BlockKind::trajectory(craft), e) })?;
        let ratio = |i: usize| match (built.powers.a[i], built.powers.b[i]) {
            (Some(a), Some(b)) => sol.get(a) - sol.get(b),
            _ => 0.0,
        };
        let slacks: Vec<(&Unchecked, f64)> = built
            .left_out
            .iter()
            .map(|r| (r, slack(scene, craft, (&built.flight, &sol), built.shifts[r.slot], ratio(r.slot), r)))
            .collect();
        let broken = slacks.iter().any(|(_, slack)| *slack < -ROW_TOLERANCE);
        match forced.as_mut() {
            Some(f) if broken => {
                if round < ACTIVE_ROUNDS {
                    for (r, _) in slacks.iter().filter(|(_, slack)| *slack < ACTIVE_MARGIN_NATS) {
                        f[r.slot].push(r.willie);
                    }
                } else {
                    forced = None;
                }
            }
            _ => return Ok((built.finish(scene, slots, craft, &sol), total)),
        }
    }
    unreachable!("the rounds end by returning")
}

/// A step's program and what reads its solution.
struct Built {
    prog: Program,
    flight: Flight,
    powers: LogPowers,
    /// The rows that could bind but were left out, and each slot's step shift.
    left_out: Vec<Unchecked>,
    shifts: Vec<f64>,
}

impl Built {
    /// The candidate slots from a solution.
    fn finish(&self, scene: &Scene, slots: &[Slot], craft: Craft, sol: &Solution) -> Vec<Slot> {
        let moved = flight::with_trajectory(scene, slots, craft, &self.flight, sol);
        let p: Vec<(f64, f64)> = (0..slots.len())
            .map(|i| match (self.powers.a[i], self.powers.b[i]) {
                (Some(a), Some(b)) => {
                    (sol.get(a).min(scene.power.p_a_max_w.ln()).exp(), sol.get(b).min(scene.power.p_j_max_w.ln()).exp())
                }
                _ => (slots[i].p_a, slots[i].p_j_hat),
            })
            .collect();
        power::with_powers(scene, &moved, &p)
    }
}

/// The program of one step: every row, or (with `forced`) each slot's active set.
fn build(
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    craft: Craft,
    trust_m: f64,
    active: Option<(&[Vec<usize>], usize)>,
) -> Built {
    let mut prog = Program::new();
    let flight: Flight = flight::flight(&mut prog, scene, solver, slots, craft, trust_m);
    let trust_log = solver.trust.log_power * trust_m / solver.trust.initial_m;
    let powers = log_powers(&mut prog, scene, slots, trust_log);
    let nats_to_mbps = scene.radio.bandwidth_hz / 1e6 / std::f64::consts::LN_2;
    let ln_noise = scene.radio.noise_w.ln();
    let mut rate = Vec::with_capacity(slots.len());
    let (mut left_out, mut shifts) = (Vec::new(), Vec::with_capacity(slots.len()));
    let n = slots.len();
    for (i, s) in slots.iter().enumerate() {
        let gains = judged_gains(scene, solver, slots, i, &s.irs_phases);
        shifts.push(gains.judging.step_shift_m());
        let q = flight.q(i);
        let interior = i > 0 && i < n - 1;
        // The pinned ends keep their rows as the paper's blocks never did (they are constants);
        // with buildings they get none.
        let sight = if interior || scene.buildings.is_empty() {
            flight::sight(&mut prog, scene, s, &gains, &flight, i, craft)
        } else {
            flight::Sight { rate: gains.cascaded[s.ue] > 0.0, willies: Vec::new() }
        };
        // A slot that transmits nothing, or whose Bob no path reaches, carries no rate.
        let (Some(a), Some(b), true) = (powers.a[i], powers.b[i], sight.rate) else {
            rate.push((Affine::constant(0.0), 0.0));
            continue;
        };
        let rows = CovertRows {
            slot: i,
            ratio: a - b,
            ratio_max: powers.ratio_max[i],
            willies: &sight.willies,
            reach_m: flight::step_reach_m(trust_m),
            active: active.map(|(f, first)| (f[i].as_slice(), first)),
        };
        let (bounds, out) = match craft {
            Craft::Uirs => uirs_bounds(
                &mut prog,
                scene,
                solver,
                s,
                &gains,
                (&q, &flight.q_lo[i]),
                &rows,
                &flight::uirs_step_leakage(scene, s, &gains, trust_m),
            ),
            Craft::Ucj => ucj_bounds(&mut prog, scene, solver, s, &gains, &q, &flight.q_lo[i], &rows),
        };
        // Bob's gain as the objective counts his rate over the slot, taken at the local point.
        let eta = drift::of_slot(scene, solver, slots, i);
        let bounds = SlotBounds { ln_signal: bounds.ln_signal + eta.ln(), ..bounds };
        left_out.extend(out);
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
        let s0 = (eta * s0.signal_w / (0.5 * s0.jam_peak_w + s0.noise_w)).ln();
        let f_lo = nats_to_mbps * softplus(s0);
        let f_lb = (Affine::from(big_s) - s0) * (nats_to_mbps * sigmoid(s0)) + f_lo;
        rate.push((f_lb, f_lo));
    }
    flight::max_min_efficiency(&mut prog, scene, slots, craft, &flight, rate, solver.objective_over);
    Built { prog, flight, powers, left_out, shifts }
}
