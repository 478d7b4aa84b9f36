//! Initial points for the multi-start planner: the paper's circles (IFTR) first, then tours.
//!
//! In the covert regime Bob's SINR is ≈ 2ε·Γ with Γ a ratio of path gains (UIRS near Bob and
//! far from the binding Willie, UCJ nearer that Willie than Bob), so geometry is the lever. A
//! tour flies both UAVs, phase by phase, toward each UE's best static UIRS and UCJ positions
//! (found by a grid search over the zone), as one convex tracking program per UAV with the
//! exact flight constraints (C1/C2 with E1, a_max, v_max, start = end), and serves that UE in
//! its phase. Starts differ in phase order (either way round the AP), phase lengths (equal, or
//! ∝ 1/R_k* so that weak UEs get more time) and an energy weight.

use nalgebra::{Vector2, Vector3};
use rayon::prelude::*;

pub mod circles;

use circles::initial_powers;
use crate::settings::SolverSettings;
use crate::conic::{Affine, Program};
use crate::links;
use crate::los;
use crate::plan::Slot;
use crate::planner::blocks::{beam, flight};
use crate::planner::covert_cap::capped_p_a;
use crate::planner::error::PlanError;
use crate::scene::{Craft, Scene};
use crate::verify;

/// One initial point, or why it could not be made.
pub struct Start {
    pub label: String,
    pub slots: Result<Vec<Slot>, PlanError>,
    /// Whether the schedule is IFTR's random draw (E13) rather than a tour's phases.
    pub random_schedule: bool,
}

/// `count` starts: the circles (or the flyable lap or hover of [`circles`]), then tours.
pub fn initial_points(scene: &Scene, solver: &SolverSettings, count: usize) -> Result<Vec<Start>, PlanError> {
    link_budget(scene)?;
    let mut out = Vec::with_capacity(count);
    let first = circles::initial_point(scene, solver);
    let (label, first) = match first {
        Ok((label, slots)) => (label.to_string(), Ok(slots)),
        Err(e) => ("circles".to_string(), Err(e)),
    };
    out.push(Start { label, slots: first, random_schedule: true });
    if count > 1 && scene.ues.len() > 1 {
        // Tours whose tracks cannot be kept D_s apart are skipped: twice as many candidates
        // are made (in parallel), the first that fly are kept, in variant order.
        let best = best_positions(scene);
        let central = central_jammer(scene, &best);
        let candidates: Vec<Start> = (0..2 * (count - 1))
            .into_par_iter()
            .map(|variant| {
                let tour = Tour::variant(scene, &best, central, variant);
                Start { label: tour.label(), slots: tour.fly(scene, solver, &hover_slots(scene)), random_schedule: false }
            })
            .collect();
        let (good, bad): (Vec<Start>, Vec<Start>) = candidates.into_iter().partition(|s| s.slots.is_ok());
        out.extend(good.into_iter().chain(bad).take(count - 1));
    }
    Ok(out)
}

/// Refuses a scene whose Bob can carry no rate wherever the UIRS flies: the best SNR of
/// some UE, at p_a^max with the IRS aligned and no jamming, over the zone at the UIRS's
/// altitude, below −120 dB (a rate under a bit per second per GHz and per 10⁶ s).
fn link_budget(scene: &Scene) -> Result<(), PlanError> {
    let l2 = scene.irs.max_array_gain();
    let z = scene.uirs.start.z;
    let mut spots = grid(scene, z, (scene.zone_radius_m / 20.0).max(1.0));
    // Right above each UE is where the cascaded gain is largest for a far AP; the grid
    // covers the rest.
    spots.extend(scene.ues.iter().map(|q_k| Vector3::new(q_k.x, q_k.y, z)).filter(|q| flyable(scene, Craft::Uirs, q)));
    let gains: Vec<Vec<f64>> = spots.iter().map(|q| links::cascaded_gains(scene, q)).collect();
    for (k, q_k) in scene.ues.iter().enumerate() {
        let best = gains.iter().map(|g| g[k]).fold(0.0, f64::max);
        if best == 0.0 {
            // Blocked from every position: name the buildings that do it.
            let mut by: Vec<usize> = spots.iter().filter_map(|q| los::blocker(&scene.buildings, &scene.ap, q).or_else(|| los::blocker(&scene.buildings, q, q_k))).collect();
            by.sort_unstable();
            by.dedup();
            return Err(PlanError::Unreachable { ue: k, altitude_m: z, buildings: by });
        }
        let snr = scene.power.p_a_max_w * l2 * best / scene.radio.noise_w;
        if !(snr >= 1e-12) {
            return Err(PlanError::WeakLink { ue: k, snr_db: 10.0 * snr.log10(), p_a_max_w: scene.power.p_a_max_w, elements: scene.irs.elements(), noise_dbm: scene.radio.noise_dbm });
        }
    }
    Ok(())
}

/// Both UAVs hovering, as the local point of the first tracking program.
fn hover_slots(scene: &Scene) -> Vec<Slot> {
    let (q_r, v_r) = circles::hover(scene, &scene.uirs);
    let (q_j, v_j) = circles::hover(scene, &scene.ucj);
    (0..scene.slots)
        .map(|i| Slot { ue: 0, p_a: 0.0, p_j_hat: 0.0, q_r: q_r[i].into(), v_r: v_r[i].into(), q_j: q_j[i].into(), v_j: v_j[i].into(), irs_phases: Vec::new() })
        .collect()
}

/// A UE's best static positions and Bob's SINR there at the covert cap.
#[derive(Debug, Clone, Copy)]
pub struct Best {
    pub q_r: Vector3<f64>,
    pub q_j: Vector3<f64>,
    pub sinr: f64,
}

/// Bob k's SINR with the UAVs at (q_r, q_j), p̂_j at its typical value and p_a at the covert
/// cap (within its own limit): ≈ 2ε·Γ where jamming dominates the noise.
fn sinr_at_cap(scene: &Scene, k: usize, q_r: &Vector3<f64>, q_j: &Vector3<f64>, p_j: f64) -> f64 {
    sinr_from(scene, k, &links::cascaded_gains(scene, q_r), &links::jam_gains(scene, q_j), p_j)
}

/// Whether a UAV's body may be at `q` (outside every building, grown by its radius).
fn flyable(scene: &Scene, craft: Craft, q: &Vector3<f64>) -> bool {
    let uav = scene.uav(craft);
    scene.buildings.iter().all(|b| !b.contains(q, uav.body_radius_m + 0.5 * uav.body_height_m))
}

fn sinr_from(scene: &Scene, k: usize, cascaded: &[f64], jam: &[f64], p_j: f64) -> f64 {
    let p_a = (links::covert_cap(scene, k, cascaded, jam) * p_j).min(scene.power.p_a_max_w);
    p_a * scene.irs.max_array_gain() * cascaded[k] / (0.5 * p_j * jam[k] + scene.radio.noise_w)
}

/// Points of the zone on a square grid of `step_m`, at altitude `z`.
fn grid(scene: &Scene, z: f64, step_m: f64) -> Vec<Vector3<f64>> {
    let r = scene.zone_radius_m;
    let count = (r / step_m).floor() as i64;
    let mut out = Vec::new();
    for i in -count..=count {
        for j in -count..=count {
            let p = Vector2::new(i as f64 * step_m, j as f64 * step_m);
            if p.norm() <= r * (1.0 - 1e-9) {
                out.push(Vector3::new(scene.ap.x + p.x, scene.ap.y + p.y, z));
            }
        }
    }
    out
}

/// Each UE's best static (q_r, q_j): a coarse grid over the zone for both, then finer grids
/// about the best pair, one UAV at a time; the two stay at least 2·D_s apart.
pub fn best_positions(scene: &Scene) -> Vec<Best> {
    let (_, p_j) = initial_powers(scene);
    let k = scene.ues.len();
    let apart = 2.0 * scene.safety_distance_m;
    let coarse = (scene.zone_radius_m / 20.0).max(1.0);
    let mut gr = grid(scene, scene.uirs.start.z, coarse);
    let mut gj = grid(scene, scene.ucj.start.z, coarse);
    gr.retain(|q| flyable(scene, Craft::Uirs, q));
    gj.retain(|q| flyable(scene, Craft::Ucj, q));
    let cascaded: Vec<Vec<f64>> = gr.iter().map(|q| links::cascaded_gains(scene, q)).collect();
    let jam: Vec<Vec<f64>> = gj.iter().map(|q| links::jam_gains(scene, q)).collect();
    (0..k)
        .map(|b| {
            let mut best = (0usize, 0usize, f64::NEG_INFINITY);
            for (i, c) in cascaded.iter().enumerate() {
                for (j, g) in jam.iter().enumerate() {
                    if (gr[i] - gj[j]).norm() < apart {
                        continue;
                    }
                    let s = sinr_from(scene, b, c, g, p_j);
                    if s > best.2 {
                        best = (i, j, s);
                    }
                }
            }
            let (mut q_r, mut q_j, mut sinr) = (gr[best.0], gj[best.1], best.2);
            // Refine one UAV at a time on grids about the current best.
            for scale in [coarse / 4.0, coarse / 16.0] {
                for craft in [Craft::Uirs, Craft::Ucj, Craft::Uirs, Craft::Ucj] {
                    let centre = if craft == Craft::Uirs { q_r } else { q_j };
                    for di in -4..=4 {
                        for dj in -4..=4 {
                            let c = centre + Vector3::new(di as f64 * scale, dj as f64 * scale, 0.0);
                            if scene.horizontal_distance_from_ap(&c) > scene.zone_radius_m * (1.0 - 1e-9) || !flyable(scene, craft, &c) {
                                continue;
                            }
                            let (r, j) = if craft == Craft::Uirs { (c, q_j) } else { (q_r, c) };
                            if (r - j).norm() < apart {
                                continue;
                            }
                            let s = sinr_at_cap(scene, b, &r, &j, p_j);
                            if s > sinr {
                                (q_r, q_j, sinr) = (r, j, s);
                            }
                        }
                    }
                }
            }
            Best { q_r, q_j, sinr }
        })
        .collect()
}

/// One UCJ position for the whole mission: the grid point that maximises the worst UE's SINR
/// with the UIRS at that UE's best position (it saves the UCJ the longest legs of a tour).
pub fn central_jammer(scene: &Scene, best: &[Best]) -> Vector3<f64> {
    let (_, p_j) = initial_powers(scene);
    let apart = 2.0 * scene.safety_distance_m;
    let step = (scene.zone_radius_m / 40.0).max(1.0);
    grid(scene, scene.ucj.start.z, step)
        .into_iter()
        .filter(|q| flyable(scene, Craft::Ucj, q))
        .map(|q| {
            let worst = best
                .iter()
                .enumerate()
                .map(|(k, b)| if (b.q_r - q).norm() < apart { 0.0 } else { sinr_at_cap(scene, k, &b.q_r, &q, p_j) })
                .fold(f64::INFINITY, f64::min);
            (q, worst)
        })
        .fold((scene.ucj.start, f64::NEG_INFINITY), |acc, x| if x.1 > acc.1 { x } else { acc })
        .0
}

/// A tour: the order of the UEs, each phase's length in slots, and the energy weight.
pub struct Tour {
    order: Vec<usize>,
    lengths: Vec<usize>,
    targets: Vec<Best>,
    /// Weight of both UAVs' propulsion (per 100 W) against the tracking distance (per 100 m).
    energy_weight: f64,
    name: String,
}

impl Tour {
    /// The `variant`-th tour, by its bits: direction (counter-clockwise first), the jammer's
    /// targets (per UE, or one central position), the energy weight (0.5 first, then 0.05),
    /// the phase lengths (equal, then ∝ 1/R_k*), and above those which UE comes first.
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
        let weights: Vec<f64> = order
            .iter()
            .map(|&b| if inverse_rate { 1.0 / best[b].sinr.max(1e-12).ln_1p() } else { 1.0 })
            .collect();
        let total: f64 = weights.iter().sum();
        let n = scene.slots;
        let mut lengths: Vec<usize> = weights.iter().map(|w| ((w / total) * n as f64).floor().max(1.0) as usize).collect();
        let assigned: usize = lengths.iter().sum();
        // Hand out what rounding left, first phase first; a phase never shrinks below one slot.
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
        let name = format!(
            "tour {} {}{}{}",
            order.iter().map(|b| b.to_string()).collect::<Vec<_>>().join("-"),
            if inverse_rate { "lengths ∝ 1/R*" } else { "equal lengths" },
            if central { ", central UCJ" } else { "" },
            if energy_weight > 0.1 { ", energy-weighted" } else { "" }
        );
        let mut targets = best.to_vec();
        if central {
            for t in &mut targets {
                t.q_j = central_q_j;
            }
        }
        Tour { order, lengths, targets, energy_weight, name }
    }

    pub fn label(&self) -> String {
        self.name.clone()
    }

    /// The UE of each slot.
    fn schedule(&self) -> Vec<usize> {
        self.order.iter().zip(&self.lengths).flat_map(|(&b, &len)| std::iter::repeat_n(b, len)).collect()
    }

    /// Flies the tour from the local point `base` (whose velocities linearise the induced
    /// power: hovering keeps that bound valid at every speed) and gives it IFTR's powers,
    /// capped where covertness needs it.
    pub fn fly(&self, scene: &Scene, solver: &SolverSettings, base: &[Slot]) -> Result<Vec<Slot>, PlanError> {
        let ues = self.schedule();
        let mut slots = base.to_vec();
        for (s, &b) in slots.iter_mut().zip(&ues) {
            s.ue = b;
        }
        // Each UAV tracks its targets on its own; then C3, linearised at the tracks, is
        // imposed on the UCJ until it holds at every instant and midpoint.
        for craft in [Craft::Uirs, Craft::Ucj] {
            slots = self.track(scene, solver, &slots, craft, false)?;
        }
        for _ in 0..4 {
            if separated(scene, &slots) {
                break;
            }
            // The UCJ gives way; where it cannot (near its pinned ends), the UIRS does.
            slots = match self.track(scene, solver, &apart(scene, &slots, Craft::Ucj), Craft::Ucj, true) {
                Ok(s) => s,
                Err(_) => self.track(scene, solver, &apart(scene, &slots, Craft::Uirs), Craft::Uirs, true)?,
            };
        }
        let (p_a0, p_j0) = initial_powers(scene);
        for s in &mut slots {
            let cap = circles::serving_cap(scene, solver, &s.q_r(), &s.q_j(), s.ue);
            s.p_j_hat = p_j0;
            s.p_a = p_a0.min(capped_p_a(solver, cap, p_j0));
        }
        beam::align(scene, &mut slots);
        let check = verify::check_slots(scene, solver, &slots);
        let failure = check.failures().next().map(|c| PlanError::TourBreaks { tour: self.name.clone(), constraint: c.name.to_string(), slot: c.slot });
        match failure {
            None => Ok(slots),
            Some(e) => Err(e),
        }
    }

    /// One tracking program for `craft`: minimise Σ‖q[n] − target[n]‖ (+ the energy weight
    /// times the propulsion power) under the exact flight constraints.
    fn track(&self, scene: &Scene, solver: &SolverSettings, slots: &[Slot], craft: Craft, with_safety: bool) -> Result<Vec<Slot>, PlanError> {
        let free = self.track_around(scene, solver, slots, craft, with_safety, None)?;
        if scene.buildings.is_empty() {
            return Ok(free);
        }
        // Around buildings: again, each kept on the side of each building where the free
        // track passes (a track that cuts through one is refused by the start's check).
        let around: Vec<Vector3<f64>> = free.iter().map(|s| s.position(craft)).collect();
        self.track_around(scene, solver, slots, craft, with_safety, Some(&around))
    }

    fn track_around(&self, scene: &Scene, solver: &SolverSettings, slots: &[Slot], craft: Craft, with_safety: bool, around: Option<&[Vector3<f64>]>) -> Result<Vec<Slot>, PlanError> {
        let mut prog = Program::new();
        // A trust region as large as the zone leaves the positions free.
        let flight = flight::flight_with(&mut prog, scene, solver, slots, craft, 4.0 * scene.zone_radius_m, with_safety, around);
        let mut cost = Affine::constant(0.0);
        for (i, s) in slots.iter().enumerate() {
            let b = s.ue;
            let target = if craft == Craft::Uirs { self.targets[b].q_r } else { self.targets[b].q_j };
            let r = prog.var();
            prog.soc(r, flight::offset_scaled(&flight.q(i), &target));
            cost = cost + r + flight.g[i].clone() * self.energy_weight;
        }
        prog.maximize(-cost);
        let sol = prog
            .solve(&solver.limits())
            .map_err(|e| PlanError::TourTracking { tour: self.name.clone(), craft, problem: e.to_string() })?;
        Ok(flight::with_trajectory(scene, slots, craft, &flight, &sol))
    }
}

/// C3 with room at every instant, slot midpoint and the last slot's end (the trajectory
/// blocks keep the same).
fn separated(scene: &Scene, slots: &[Slot]) -> bool {
    let need = scene.safety_distance_m * 1.05 + (scene.uirs.a_max_mps2 + scene.ucj.a_max_mps2) * scene.slot_s * scene.slot_s;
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
            if v.norm() > 1e-9 { Vector2::new(-v.y, v.x) / v.norm() } else { Vector2::new(1.0, 0.0) }
        };
        let q = if d.norm() < want { Vector3::new(other.x + dir.x * want, other.y + dir.y * want, me.z) } else { me };
        s.set_state(craft, q, Vector3::zeros());
    }
    out
}
