//! Tours: both UAVs track targets slot by slot, as one convex tracking program per UAV with
//! the exact flight constraints (C1/C2 with E1, a_max, v_max, start = end), then C3 where the
//! tracks come too close. The classic tours ([`Tour::variant`]) fly phase by phase toward each
//! UE's best static positions and serve that UE in its phase; the window tours
//! ([`super::windows`]) fly timed routes between serving pairs.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use nalgebra::{Vector2, Vector3};
use rayon::prelude::*;

use super::circles::initial_powers;
use super::{powers_at_cap, Best, Start};
use crate::conic::{Affine, Program};
use crate::links::{Judging, SlotGains};
use crate::plan::Slot;
use crate::planner::blocks::flight;
use crate::planner::covert_cap::capped_p_a;
use crate::planner::error::PlanError;
use crate::scene::{Craft, Scene};
use crate::settings::SolverSettings;

/// A tour: each slot's Bob and each UAV's target, the energy weight, and where the tracks
/// keep to the buildings' sides.
pub struct Tour {
    name: String,
    /// The UE of each slot.
    ues: Vec<usize>,
    /// Per slot, the UIRS's and the UCJ's targets.
    targets: [Vec<Vector3<f64>>; 2],
    /// Weight of both UAVs' propulsion (per 100 W) against the tracking distance (per 100 m).
    energy_weight: f64,
    /// Per UAV, the path whose sides of each building the track keeps; None: the side where
    /// a first, unconstrained track passes.
    around: Option<[Vec<Vector3<f64>>; 2]>,
    /// Slots whose Bob is chosen once the UAVs are flown: the UE served best there (the legs
    /// between serving pairs); a slot where none is served keeps its UE at p_a = 0.
    open: Vec<bool>,
    /// Per slot, the weight of its tracking distance (None: 1 in every slot).
    weights: Option<Vec<f64>>,
    /// Per slot, how far at most each UAV may be from its target (∞: no bound), where the
    /// track must reach a window; a tour whose bounds cannot be kept is flown without them.
    reach: Option<[Vec<f64>; 2]>,
    /// Slots whose positions are their targets exactly (a detour from a plan keeps the plan
    /// outside its stretch); empty: none.
    pinned: Vec<bool>,
    /// Tracking programs solved so far, and clarabel's time on them in µs.
    solves: AtomicUsize,
    solver_us: AtomicU64,
}

impl Tour {
    /// A tour with the given per-slot UEs and targets.
    pub fn new(name: String, ues: Vec<usize>, targets: [Vec<Vector3<f64>>; 2], energy_weight: f64) -> Tour {
        let open = vec![false; ues.len()];
        Tour {
            name,
            ues,
            targets,
            energy_weight,
            around: None,
            open,
            weights: None,
            reach: None,
            pinned: Vec::new(),
            solves: AtomicUsize::new(0),
            solver_us: AtomicU64::new(0),
        }
    }

    /// Keeps each UAV's track on the sides of the buildings where `paths` pass.
    pub fn around(mut self, paths: [Vec<Vector3<f64>>; 2]) -> Tour {
        self.around = Some(paths);
        self
    }

    /// Weighs each slot's tracking distance by `weights`.
    pub fn weighted(mut self, weights: Vec<f64>) -> Tour {
        self.weights = Some(weights);
        self
    }

    /// Keeps each UAV within `radii` (per UAV, per slot) of its target (∞: free).
    pub fn reaching(mut self, radii: [Vec<f64>; 2]) -> Tour {
        self.reach = Some(radii);
        self
    }

    /// Holds each slot marked in `pinned` at its targets (the mission's ends stay the start).
    pub fn pinned(mut self, pinned: Vec<bool>) -> Tour {
        self.pinned = pinned;
        self
    }

    /// How many tracking programs its flights have solved, and clarabel's time on them, s.
    pub fn solves(&self) -> (usize, f64) {
        (self.solves.load(Ordering::Relaxed), self.solver_us.load(Ordering::Relaxed) as f64 * 1e-6)
    }

    /// Chooses the Bob of the slots marked in `open` after the flight.
    pub fn open(mut self, open: Vec<bool>) -> Tour {
        self.open = open;
        self
    }

    /// The `variant`-th classic tour, by its bits: direction (counter-clockwise first), the
    /// jammer's targets (per UE, or one central position), the energy weight (0.5 first, then
    /// 0.05), the phase lengths (equal, then ∝ 1/R_k*), and above those which UE comes first.
    pub fn variant(scene: &Scene, best: &[Best], central_q_j: Vector3<f64>, variant: usize) -> Tour {
        let k = scene.ues.len();
        let angle = |p: &Vector3<f64>| (p.y - scene.ap.y).atan2(p.x - scene.ap.x);
        // UEs by angle about the AP, beginning with the one nearest the UIRS start's angle.
        let a0 = angle(&scene.uirs.start);
        let mut order: Vec<usize> = (0..k).collect();
        let rel = |b: usize| (angle(&scene.ues[b]) - a0).rem_euclid(2.0 * std::f64::consts::PI);
        order.sort_by(|&x, &y| rel(x).total_cmp(&rel(y)));
        let clockwise = variant % 2 == 1;
        if clockwise {
            order[1..].reverse();
        }
        order.rotate_left((variant / 16) % k);
        let central = (variant / 2) % 2 == 1;
        // Some weight always: it bounds the propulsion epigraph's variables.
        let energy_weight = if (variant / 4) % 2 == 1 { 0.05 } else { 0.5 };
        let inverse_rate = (variant / 8) % 2 == 1;
        let weights: Vec<f64> =
            order.iter().map(|&b| if inverse_rate { 1.0 / best[b].sinr.max(1e-12).ln_1p() } else { 1.0 }).collect();
        let lengths = phase_lengths(&weights, scene.slots);
        let name = format!(
            "tour {} {}{}{}",
            order.iter().map(|b| b.to_string()).collect::<Vec<_>>().join("-"),
            if inverse_rate { "lengths ∝ 1/R*" } else { "equal lengths" },
            if central { ", central UCJ" } else { "" },
            if energy_weight > 0.1 { ", energy-weighted" } else { "" }
        );
        let ues: Vec<usize> = order.iter().zip(&lengths).flat_map(|(&b, &len)| std::iter::repeat_n(b, len)).collect();
        let q_j = |b: usize| if central { central_q_j } else { best[b].q_j };
        let targets = [ues.iter().map(|&b| best[b].q_r).collect(), ues.iter().map(|&b| q_j(b)).collect()];
        Tour::new(name, ues, targets, energy_weight)
    }

    /// Flies the tour from the local point `base` (whose velocities linearise the induced
    /// power: hovering keeps that bound valid at every speed), chooses the open slots' Bobs,
    /// and gives it IFTR's powers, capped where covertness needs it.
    pub fn fly(&self, scene: &Scene, solver: &SolverSettings, base: &[Slot]) -> Result<Vec<Slot>, PlanError> {
        match self.fly_reaching(scene, solver, base, self.reach.as_ref()) {
            Err(_) if self.reach.is_some() => self.fly_reaching(scene, solver, base, None),
            flown => flown,
        }
    }

    fn fly_reaching(
        &self,
        scene: &Scene,
        solver: &SolverSettings,
        base: &[Slot],
        reach: Option<&[Vec<f64>; 2]>,
    ) -> Result<Vec<Slot>, PlanError> {
        let mut slots = base.to_vec();
        for (s, &b) in slots.iter_mut().zip(&self.ues) {
            s.ue = b;
        }
        // Each UAV tracks its targets on its own; then C3, linearised at the tracks, is
        // imposed on the UCJ until it holds at every instant and midpoint.
        for craft in [Craft::Uirs, Craft::Ucj] {
            slots = self.track(scene, solver, &slots, craft, false, reach)?;
        }
        for _ in 0..4 {
            if separated(scene, &slots) {
                break;
            }
            // The UCJ gives way; where it cannot (near its pinned ends), the UIRS does.
            slots = match self.track(scene, solver, &apart(scene, &slots, Craft::Ucj), Craft::Ucj, true, reach) {
                Ok(s) => s,
                Err(_) => self.track(scene, solver, &apart(scene, &slots, Craft::Uirs), Craft::Uirs, true, reach)?,
            };
        }
        if self.open.iter().any(|&o| o) {
            choose_open(scene, solver, &mut slots, &self.open);
        }
        powers_at_cap(scene, solver, &mut slots);
        Ok(slots)
    }

    /// One tracking program for `craft`: minimise Σ‖q[n] − target[n]‖ (+ the energy weight
    /// times the propulsion power) under the exact flight constraints.
    fn track(
        &self,
        scene: &Scene,
        solver: &SolverSettings,
        slots: &[Slot],
        craft: Craft,
        with_safety: bool,
        reach: Option<&[Vec<f64>; 2]>,
    ) -> Result<Vec<Slot>, PlanError> {
        if let Some(paths) = &self.around {
            // Where the given path's sides leave the program no room (it may not be flyable),
            // the sides of the free track, as for the other tours.
            if let Ok(s) =
                self.track_around(scene, solver, slots, craft, with_safety, Some(&paths[craft as usize]), reach)
            {
                return Ok(s);
            }
        }
        let free = self.track_around(scene, solver, slots, craft, with_safety, None, reach)?;
        if scene.buildings.is_empty() {
            return Ok(free);
        }
        // Around buildings: again, each kept on the side of each building where the free
        // track passes (a track that cuts through one is refused by the start's check).
        let around: Vec<Vector3<f64>> = free.iter().map(|s| s.position(craft)).collect();
        self.track_around(scene, solver, slots, craft, with_safety, Some(&around), reach)
    }

    #[allow(clippy::too_many_arguments)]
    fn track_around(
        &self,
        scene: &Scene,
        solver: &SolverSettings,
        slots: &[Slot],
        craft: Craft,
        with_safety: bool,
        around: Option<&[Vector3<f64>]>,
        reach: Option<&[Vec<f64>; 2]>,
    ) -> Result<Vec<Slot>, PlanError> {
        let mut prog = Program::new();
        // A trust region as large as the zone leaves the positions free.
        let flight =
            flight::flight_with(&mut prog, scene, solver, slots, craft, 4.0 * scene.zone_radius_m, with_safety, around);
        let mut cost = Affine::constant(0.0);
        let last = slots.len() - 1;
        for (i, target) in self.targets[craft as usize].iter().enumerate() {
            if self.pinned.get(i).is_some_and(|&p| p) {
                // The ends are the start already: a second equality would only repeat it.
                if i != 0 && i != last {
                    prog.eq(flight.p[i][0] - target.x / flight::LENGTH_M);
                    prog.eq(flight.p[i][1] - target.y / flight::LENGTH_M);
                }
                // Its propulsion stays weighed: the weight bounds the epigraph's variable.
                cost = cost + flight.g[i].clone() * self.energy_weight;
                continue;
            }
            let r = prog.var();
            prog.soc(r, flight::offset_scaled(&flight.q(i), target));
            let distance = match &self.weights {
                Some(w) => Affine::from(r) * w[i],
                None => Affine::from(r),
            };
            cost = cost + distance + flight.g[i].clone() * self.energy_weight;
            if let Some(&radius) = reach.and_then(|r| r[craft as usize].get(i)).filter(|r| r.is_finite()) {
                prog.soc(Affine::constant(radius / flight::LENGTH_M), flight::offset_scaled(&flight.q(i), target));
            }
        }
        prog.maximize(-cost);
        let solved = prog.solve(&solver.limits());
        self.solves.fetch_add(1, Ordering::Relaxed);
        let spent = match &solved {
            Ok(sol) => sol.stats.solver_s,
            Err(e) => e.stats().solver_s,
        };
        self.solver_us.fetch_add((spent * 1e6) as u64, Ordering::Relaxed);
        let sol =
            solved.map_err(|e| PlanError::TourTracking { tour: self.name.clone(), craft, problem: e.to_string() })?;
        let out = flight::with_trajectory(scene, slots, craft, &flight, &sol);
        // A solve short of full accuracy (clarabel's "almost") can end far outside the
        // limits of a nearly infeasible program: such a track is no track.
        if sol.stats.almost {
            let uav = scene.uav(craft);
            let speed = out.iter().map(|s| s.velocity(craft).norm()).fold(0.0, f64::max);
            let accel = out
                .windows(2)
                .map(|w| (w[1].velocity(craft) - w[0].velocity(craft)).norm() / scene.slot_s)
                .fold(0.0, f64::max);
            if speed > uav.plan_v_max_mps() * (1.0 + 1e-6) || accel > uav.plan_a_max_mps2() * (1.0 + 1e-6) {
                return Err(PlanError::TourTracking {
                    tour: self.name.clone(),
                    craft,
                    problem: format!("the inexact solve flies {speed:.2} m/s and {accel:.2} m/s² against limits of {} m/s and {} m/s²", uav.plan_v_max_mps(), uav.plan_a_max_mps2()),
                });
            }
        }
        Ok(out)
    }
}

impl Start for Tour {
    fn label(&self) -> String {
        self.name.clone()
    }

    fn slots(&self, scene: &Scene, solver: &SolverSettings) -> Result<Vec<Slot>, PlanError> {
        self.fly(scene, solver, &super::hover_slots(scene))
    }
}

/// Phase lengths in slots ∝ `weights`, summing to `n`: the floors, then what rounding left
/// handed out first phase first; a phase never shrinks below one slot.
pub fn phase_lengths(weights: &[f64], n: usize) -> Vec<usize> {
    let k = weights.len();
    let total: f64 = weights.iter().sum();
    let mut lengths: Vec<usize> = weights.iter().map(|w| ((w / total) * n as f64).floor().max(1.0) as usize).collect();
    let assigned: usize = lengths.iter().sum();
    let mut i = 0;
    let mut rest = n as i64 - assigned as i64;
    while rest != 0 {
        let at = i % k;
        if rest > 0 {
            lengths[at] += 1;
            rest -= 1;
        } else if lengths[at] > 1 {
            lengths[at] -= 1;
            rest += 1;
        }
        i += 1;
    }
    lengths
}

/// C3 with room at every instant, slot midpoint and the last slot's end (the trajectory
/// blocks keep the same).
fn separated(scene: &Scene, slots: &[Slot]) -> bool {
    let need = scene.safety_distance_m * 1.05
        + (scene.uirs.plan_a_max_mps2() + scene.ucj.plan_a_max_mps2()) * scene.slot_s * scene.slot_s;
    let last = &slots[slots.len() - 1];
    let end = (last.q_r() + last.v_r() * scene.slot_s) - (last.q_j() + last.v_j() * scene.slot_s);
    let rel: Vec<Vector3<f64>> = slots.iter().map(|s| s.q_r() - s.q_j()).chain([end]).collect();
    rel.windows(2).all(|w| w[0].norm() >= need && w[1].norm() >= need && ((w[0] + w[1]) * 0.5).norm() >= need)
}

/// The local point of a C3 pass for `craft`: hovering (so the induced-power bound holds at
/// any speed), and pushed 1.5·D_s away from the other UAV where the tracks come closer, so
/// that C3's linearisation is a half-plane beside the other UAV rather than an empty one.
fn apart(scene: &Scene, slots: &[Slot], craft: Craft) -> Vec<Slot> {
    let want = 1.5 * scene.safety_distance_m;
    let mut out = slots.to_vec();
    for s in &mut out {
        let (me, other) = (s.position(craft), s.position(craft.other()));
        let d = (me - other).xy();
        let dir = if d.norm() > 1e-6 {
            d / d.norm()
        } else {
            // Coincident: step aside, perpendicular to the other's velocity (or along x).
            let v = s.velocity(craft.other()).xy();
            if v.norm() > 1e-9 {
                Vector2::new(-v.y, v.x) / v.norm()
            } else {
                Vector2::new(1.0, 0.0)
            }
        };
        let q = if d.norm() < want { Vector3::new(other.x + dir.x * want, other.y + dir.y * want, me.z) } else { me };
        s.set_state(craft, q, Vector3::zeros());
    }
    out
}

/// Bob `bob`'s rate with the UAVs at (q_r, q_j), the IRS aligned to him, IFTR's p̂_j and p_a at
/// the covert cap as a tour gives it.
pub fn served_rate(scene: &Scene, solver: &SolverSettings, q_r: &Vector3<f64>, q_j: &Vector3<f64>, bob: usize) -> f64 {
    let (p_a0, p_j0) = initial_powers(scene);
    let g = SlotGains::aligned(scene, q_r, q_j, bob, Judging::planned(scene, solver));
    if g.cascaded[bob] <= 0.0 {
        return 0.0;
    }
    let p_a = p_a0.min(capped_p_a(solver, g.covert_cap(scene, bob), p_j0));
    g.bob(scene, bob, p_a, p_j0).rate_lower_bound(scene.radio.bandwidth_hz)
}

/// The Bob of each open slot, from where the UAVs were flown: slots that can serve few UEs
/// first, each to the UE whose efficiency it raises most in proportion to what that UE
/// already has (the slots not open count as theirs); a slot that serves none keeps its UE
/// (its p_a will be 0).
pub fn choose_open(scene: &Scene, solver: &SolverSettings, slots: &mut [Slot], open: &[bool]) {
    let k = scene.ues.len();
    let mut have = vec![0.0; k];
    for (s, _) in slots.iter().zip(open).filter(|(_, &o)| !o) {
        have[s.ue] += served_rate(scene, solver, &s.q_r(), &s.q_j(), s.ue);
    }
    let rates: Vec<Vec<f64>> =
        slots
            .par_iter()
            .zip(open)
            .map(|(s, &o)| {
                if o {
                    (0..k).map(|b| served_rate(scene, solver, &s.q_r(), &s.q_j(), b)).collect()
                } else {
                    Vec::new()
                }
            })
            .collect();
    let servable = |r: &Vec<f64>| r.iter().filter(|&&x| x > 0.0).count();
    let mut order: Vec<usize> = (0..slots.len()).filter(|&i| servable(&rates[i]) > 0).collect();
    order.sort_by_key(|&i| servable(&rates[i]));
    for i in order {
        let r = &rates[i];
        let best = (0..k)
            .filter(|&b| r[b] > 0.0)
            .max_by(|&a, &b| (r[a] / (have[a] + 1.0)).total_cmp(&(r[b] / (have[b] + 1.0))));
        if let Some(b) = best {
            slots[i].ue = b;
            have[b] += r[b];
        }
    }
}
