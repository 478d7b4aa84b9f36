//! Moves that are not local: where a better window lies behind a shadow, the trajectory
//! blocks (half-planes chosen at the local point) never carry a UAV there. The detour takes
//! the plan's worst UE to one of his serving pairs ([`crate::windows`]) and back: both UAVs
//! leave the plan at one slot, fly a timed route around the buildings to the pair, dwell
//! there, and fly back to rejoin the plan; outside that stretch and the half second on
//! either side that the track needs to blend in, the trajectories are kept exactly. It is
//! proposed only where the true mAEE rises; the blocks then refine it.
//!
//! Which pair, where and for how long are chosen on a prediction from each slot's share of
//! its Bob's efficiency: what every UE loses in the stretch, and the dwell slots shared out
//! among the UEs the pair serves (hovering) by water-filling ([`level`]). The best two
//! predictions are flown by the tours' tracking program ([`Tour`], pinned outside the
//! stretch); each changed slot gets p_a at its covert cap within the power the plan spent
//! there, and the schedule and power blocks rebalance the whole plan, each step under the
//! one acceptance rule (every constraint checked as the verifier checks it).

use std::sync::OnceLock;

use nalgebra::{Vector2, Vector3};
use rayon::prelude::*;

use super::blocks::power::Power;
use super::blocks::schedule::Schedule;
use super::blocks::{beam, schedule_power, Block};
use super::covert_cap::{capped_p_a, judged_gains};
use super::error::PlanError;
use super::sca::{self, Outcome};
use super::starts::routes::{self, Obstacles, Profile};
use super::starts::tours::{served_rate, Tour};
use super::starts::windows::MAX_WINDOW_UES;
use crate::plan::{hover_power, metrics, slot_power_on, slot_rate_on, BlockKind, Slot, Termination};
use crate::scene::{Craft, Scene};
use crate::settings::{SchedulePower, SolverSettings};
use crate::windows::{Pair, Windows};

/// Serving pairs of the worst UE a detour is planned to: near the plan at [`HUBS`] instants,
/// then spread over his windows, then his best.
const PAIRS: usize = 6;
const HUBS: usize = 4;
const PAIR_SPREAD_M: f64 = 20.0;

/// Detours flown (the best predictions, each to another pair).
const FLOWN: usize = 2;

/// Where a detour may leave the plan: about this many instants over the mission.
const DEPARTURES: usize = 100;

/// The legs' cruise speed and acceleration as fractions of the limits (the tracking program
/// rounds the corners with the rest), and how much more the tracking weighs a dwell slot.
const CRUISE_SPEED: f64 = 0.97;
const CRUISE_ACCEL: f64 = 0.9;
const DWELL_WEIGHT: f64 = 5.0;
const ENERGY_WEIGHT: f64 = 0.05;

/// How long the track has to blend into the plan on either side of a stretch, s.
const GUARD_S: f64 = 0.5;

/// A stretch is flown where its predicted mAEE beats the plan's by this fraction.
const PREDICTED_GAIN: f64 = 1e-3;

/// Whether a scene gets the detour: among buildings, with no more UEs than window tours are
/// made for, and a whole mission (a re-plan's leg polishes the plan in flight: its windows
/// and round trips would be judged from where the leg starts, not where the mission ends).
pub fn applies(scene: &Scene) -> bool {
    !scene.buildings.is_empty() && scene.ues.len() <= MAX_WINDOW_UES && scene.leg.is_none()
}

/// The detour block; the scene's windows are made on its first call.
#[derive(Default)]
pub struct Detour {
    windows: OnceLock<Windows>,
}

impl Block for Detour {
    fn kind(&self) -> BlockKind {
        BlockKind::Detour
    }

    fn propose(
        &self,
        scene: &Scene,
        solver: &SolverSettings,
        slots: &[Slot],
    ) -> Result<(Vec<Slot>, Outcome), PlanError> {
        let windows = self.windows.get_or_init(|| Windows::of(scene, solver));
        let (proposal, (solves, solver_s)) = detour(scene, solver, windows, slots);
        // No stretch that pays: the plan as it was, and the history says so.
        let termination = if proposal.is_some() { Termination::Converged } else { Termination::NoProgress };
        let proposal = proposal.unwrap_or_else(|| slots.to_vec());
        Ok((proposal, Outcome { solver_s, solves, termination, ..Outcome::default() }))
    }
}

/// A detour: leave the plan at slot `leave`, reach the pair at `arrive`, dwell until
/// `depart`, rejoin the plan at `rejoin`; `value` its predicted mAEE ([`level`]).
#[derive(Debug, Clone)]
struct Stretch {
    pair: Pair,
    leave: usize,
    arrive: usize,
    depart: usize,
    rejoin: usize,
    value: f64,
}

/// What the tracking programs cost: solves, and clarabel's seconds.
type Cost = (usize, f64);

/// The best detour of the plan's worst UE that the true mAEE prefers to `slots` (None where
/// none does), and what its flights cost.
fn detour(scene: &Scene, solver: &SolverSettings, windows: &Windows, slots: &[Slot]) -> (Option<Vec<Slot>>, Cost) {
    let n = slots.len();
    let k = scene.ues.len();
    let over = solver.objective_over;
    if n < 8 || k < 2 {
        return (None, (0, 0.0));
    }
    // Each slot's share of its Bob's efficiency, and every UE's sums up to each slot: the terms
    // and the order of `metrics`, so the least of the totals is the plan's mAEE.
    let share: Vec<f64> = (0..n)
        .into_par_iter()
        .map(|i| slot_rate_on(scene, over, slots, i) / slot_power_on(scene, over, slots, i) / n as f64)
        .collect();
    let mut before = vec![vec![0.0; n + 1]; k];
    for (i, s) in slots.iter().enumerate() {
        for (b, sums) in before.iter_mut().enumerate() {
            sums[i + 1] = sums[i] + if s.ue == b { share[i] } else { 0.0 };
        }
    }
    let efficiency: Vec<f64> = before.iter().map(|s| s[n]).collect();
    let Some((worst, &current)) = efficiency.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)) else {
        return (None, (0, 0.0));
    };
    let hubs: Vec<[Vector2<f64>; 2]> = (1..=HUBS)
        .map(|h| {
            let s = &slots[h * n / (HUBS + 1)];
            [s.q_r().xy(), s.q_j().xy()]
        })
        .collect();
    let pairs = windows.pairs(scene, solver, worst, PAIRS, PAIR_SPREAD_M, &hubs);
    let obstacles = [Obstacles::of(scene, Craft::Uirs), Obstacles::of(scene, Craft::Ucj)];
    // Slots left free on either side of a stretch for the track to blend into the plan (the
    // legs' times already count braking from the plan's speed).
    let guard = (GUARD_S / scene.slot_s).ceil() as usize;
    let hover = hover_power(scene) * n as f64;
    let predict = |pair: &Pair| -> Option<Stretch> {
        // Each UE's share of a dwell slot at the pair, served there.
        let dwell: Vec<f64> = (0..k).map(|b| served_rate(scene, solver, &pair.q_r, &pair.q_j, b) / hover).collect();
        if dwell[worst] <= 0.0 {
            return None;
        }
        let step = (n / DEPARTURES).max(1);
        // Slots to fly between the plan at slot i and the pair (either way), on the lattice.
        let legs: Vec<Option<usize>> = (0..n)
            .map(|i| {
                if i % step != 0 || i <= guard || i + guard + 1 >= n {
                    return None;
                }
                leg_slots(scene, &obstacles, &slots[i], pair)
            })
            .collect();
        let lost = |b: usize, from: usize, to: usize| before[b][to] - before[b][from];
        let mut best: Option<Stretch> = None;
        for (leave, out) in legs.iter().enumerate().filter_map(|(i, l)| l.map(|l| (i, l))) {
            let arrive = leave + out.max(1);
            let mut slots_at = 1;
            while arrive + slots_at < n {
                let depart = arrive + slots_at;
                let Some(rejoin) = (depart..n).find(|&m| legs[m].is_some_and(|l| m >= depart + l.max(1))) else {
                    break;
                };
                let kept: Vec<f64> = (0..k).map(|b| efficiency[b] - lost(b, leave, rejoin)).collect();
                let value = level(&kept, &dwell, slots_at as f64);
                if best.as_ref().is_none_or(|s| value > s.value) {
                    best = Some(Stretch { pair: *pair, leave, arrive, depart, rejoin, value });
                }
                slots_at = (slots_at * 3).div_ceil(2).max(slots_at + 1);
            }
        }
        best
    };
    let mut predicted: Vec<Stretch> =
        pairs.par_iter().filter_map(predict).filter(|s| s.value > current * (1.0 + PREDICTED_GAIN)).collect();
    predicted.sort_by(|a, b| b.value.total_cmp(&a.value));
    predicted.truncate(FLOWN);
    let flown: Vec<(Option<Vec<Slot>>, Cost)> =
        predicted.par_iter().map(|s| fly(scene, solver, &obstacles, slots, worst, s, guard)).collect();
    let cost = flown.iter().fold((0, 0.0), |(n, t), f| (n + f.1 .0, t + f.1 .1));
    let best = flown
        .into_iter()
        .filter_map(|f| f.0)
        .map(|out| (metrics(scene, over, &out).maee, out))
        .filter(|f| f.0 > current)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|f| f.1);
    (best, cost)
}

/// The mAEE once `slots` dwell slots are shared out among the UEs they serve: each UE's
/// efficiency `kept` outside them, `dwell` his share of one of them (0: not served there);
/// the dwell raises the lowest of those it serves to a common level (water-filling), the
/// others keep what they have.
fn level(kept: &[f64], dwell: &[f64], slots: f64) -> f64 {
    let served: Vec<usize> = (0..kept.len()).filter(|&b| dwell[b] > 0.0).collect();
    let needed = |t: f64| served.iter().map(|&b| ((t - kept[b]) / dwell[b]).max(0.0)).sum::<f64>();
    let mut lo = served.iter().map(|&b| kept[b]).fold(f64::INFINITY, f64::min);
    let mut hi = served.iter().map(|&b| kept[b] + slots * dwell[b]).fold(f64::NEG_INFINITY, f64::max);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if needed(mid) > slots {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (0..kept.len()).filter(|&b| dwell[b] <= 0.0).map(|b| kept[b]).fold(lo, f64::min)
}

/// The slots both UAVs need between the plan's positions in `slot` and `pair` (the slower
/// UAV's route at the cruise law, and the time to brake from the plan's speed there), or None
/// where a route is blocked.
fn leg_slots(scene: &Scene, obstacles: &[Obstacles; 2], slot: &Slot, pair: &Pair) -> Option<usize> {
    let mut slowest: f64 = 0.0;
    for craft in [Craft::Uirs, Craft::Ucj] {
        let route = obstacles[craft as usize].route(&slot.position(craft).xy(), &pair.position(craft).xy())?;
        let (law, brake) = cruise(scene, craft, slot.velocity(craft).norm());
        slowest = slowest.max(Profile::along(&route, law).least_time() + brake);
    }
    Some((slowest / scene.slot_s).ceil() as usize)
}

/// A UAV's cruise law between rests, and the time to brake from `speed` at its acceleration.
fn cruise(scene: &Scene, craft: Craft, speed: f64) -> (routes::Law, f64) {
    let uav = scene.uav(craft);
    let accel = CRUISE_ACCEL * uav.plan_a_max_mps2();
    (routes::Law { v_in: 0.0, v_out: 0.0, v_max: CRUISE_SPEED * uav.plan_v_max_mps(), accel }, speed / accel)
}

/// Flies stretch `s`: targets along the routes out and back, the pair in between, the plan's
/// positions elsewhere, pinned from `guard` slots beyond the stretch. Each slot of the
/// stretch serves the UE it reaches best (`worst` where it serves none); the changed slots
/// keep the plan's jamming power and get phases aligned to their Bob and p_a at their covert
/// cap, within the power the plan spent there; the schedule and power blocks then rebalance,
/// each step under the acceptance rule. The slots (None where the flight or the check
/// fails), and what the flight cost.
fn fly(
    scene: &Scene,
    solver: &SolverSettings,
    obstacles: &[Obstacles; 2],
    slots: &[Slot],
    worst: usize,
    s: &Stretch,
    guard: usize,
) -> (Option<Vec<Slot>>, Cost) {
    let n = slots.len();
    let dt = scene.slot_s;
    let mut targets: [Vec<Vector3<f64>>; 2] =
        [Craft::Uirs, Craft::Ucj].map(|c| slots.iter().map(|x| x.position(c)).collect());
    for craft in [Craft::Uirs, Craft::Ucj] {
        let at = |i: usize| slots[i].position(craft);
        let place = s.pair.position(craft);
        let routes = obstacles[craft as usize]
            .route(&at(s.leave).xy(), &place.xy())
            .zip(obstacles[craft as usize].route(&place.xy(), &at(s.rejoin).xy()));
        let Some((out, back)) = routes else { return (None, (0, 0.0)) };
        let t = &mut targets[craft as usize];
        let z = place.z;
        // Each leg timed once by its profile, then sampled at its slots.
        let law = cruise(scene, craft, 0.0).0;
        let mut along = |route: &[Vector2<f64>], from: usize, to: usize| {
            let profile = Profile::along(route, law);
            for (i, x) in t.iter_mut().enumerate().take(to).skip(from) {
                let p = routes::point_at(route, profile.arc_at((to - from) as f64 * dt, (i - from) as f64 * dt));
                *x = Vector3::new(p.x, p.y, z);
            }
        };
        along(&out, s.leave, s.arrive);
        along(&back, s.depart, s.rejoin);
        for x in &mut t[s.arrive..s.depart] {
            *x = place;
        }
    }
    let (free_from, free_to) = (s.leave.saturating_sub(guard).max(1), (s.rejoin + guard).min(n - 2));
    let ues: Vec<usize> = (0..n).map(|i| if (s.arrive..s.depart).contains(&i) { worst } else { slots[i].ue }).collect();
    // Every slot of the stretch serves whom it reaches best, the dwell shared among the UEs
    // the pair serves (the worst UE where it serves none).
    let open: Vec<bool> = (0..n).map(|i| (s.leave..s.rejoin).contains(&i)).collect();
    let weights: Vec<f64> =
        (0..n).map(|i| if (s.arrive..s.depart).contains(&i) { DWELL_WEIGHT } else { 1.0 }).collect();
    let pinned: Vec<bool> = (0..n).map(|i| i < free_from || i > free_to).collect();
    let paths = targets.clone();
    let tour = Tour::new(format!("detour to UE {worst}'s window"), ues, targets, ENERGY_WEIGHT)
        .weighted(weights)
        .open(open)
        .pinned(pinned)
        .around(paths);
    let flown = tour.fly(scene, solver, slots);
    let cost = tour.solves();
    let Ok(flown) = flown else { return (None, cost) };
    // The plan exactly where it was pinned.
    let mut out: Vec<Slot> = slots.to_vec();
    let changed = free_from - 1..=(free_to + 1).min(n - 1);
    out[free_from..=free_to].clone_from_slice(&flown[free_from..=free_to]);
    // The velocities into and out of the free stretch from the positions on either side
    // (the solved ones differ from them by the solver's residuals, which C1 would count).
    for craft in [Craft::Uirs, Craft::Ucj] {
        for i in [free_from - 1, free_to] {
            let q = out[i].position(craft);
            let next = out[i + 1].position(craft);
            out[i].set_state(craft, q, (next - q) / dt);
        }
    }
    beam::align(scene, &mut out[changed.clone()]);
    let spent: f64 = slots[changed.clone()].iter().map(|x| x.p_a + x.p_j_hat).sum();
    let caps: Vec<f64> = changed
        .clone()
        .map(|i| {
            let g = judged_gains(scene, solver, &out, i, &out[i].irs_phases);
            if g.cascaded[out[i].ue] > 0.0 {
                g.covert_cap(scene, out[i].ue)
            } else {
                0.0
            }
        })
        .collect();
    for (i, cap) in changed.clone().zip(caps) {
        let x = &mut out[i];
        x.p_j_hat = slots[i].p_j_hat;
        x.p_a = scene.power.p_a_max_w.min(capped_p_a(solver, cap, x.p_j_hat));
    }
    // Within what the stretch spent: its AP power scaled down where it spends more.
    let now: f64 = out[changed.clone()].iter().map(|x| x.p_a + x.p_j_hat).sum();
    let p_a_now: f64 = out[changed.clone()].iter().map(|x| x.p_a).sum();
    if now > spent && p_a_now > 0.0 {
        let scale = ((p_a_now - (now - spent)) / p_a_now).max(0.0);
        for x in &mut out[changed.clone()] {
            x.p_a *= scale;
        }
    }
    let Some(mut value) = sca::accept(scene, solver, 0.0, &out).map(|m| m.maee) else { return (None, cost) };
    // The schedule and the powers rebalanced for the new stretch (the worst UE's gain is
    // shared with those tied with him), each proposal under the one acceptance rule.
    let mut cost = cost;
    let rebalance: Vec<Box<dyn Block>> = match solver.schedule_power {
        SchedulePower::Separate => vec![Box::new(Schedule), Box::new(Power)],
        SchedulePower::Joint => vec![Box::new(schedule_power::SchedulePower)],
    };
    for block in rebalance {
        let Ok((proposal, outcome)) = block.propose(scene, solver, &out) else { continue };
        cost = (cost.0 + outcome.solves, cost.1 + outcome.solver_s);
        if let Some(m) = sca::accept(scene, solver, value, &proposal) {
            (out, value) = (proposal, m.maee);
        }
    }
    (Some(out), cost)
}
