//! Initial points for the multi-start planner, each behind the [`Start`] trait: the paper's
//! circles (IFTR) first, then tours, and in a city the window tours.
//!
//! In the covert regime Bob's SINR is ≈ 2ε·Γ with Γ a ratio of path gains (UIRS near Bob and
//! far from the binding Willie, UCJ nearer that Willie than Bob), so geometry is the lever. A
//! tour ([`tours`]) flies both UAVs, phase by phase, toward each UE's best static UIRS and UCJ
//! positions (found by a grid search over the zone) and serves that UE in its phase; starts
//! differ in phase order (either way round the AP), phase lengths (equal, or ∝ 1/R_k*) and an
//! energy weight. Among buildings a window tour ([`windows`]) flies timed routes around the
//! tall ones between each UE's serving pair of places (its window, [`crate::windows`]) and
//! dwells there for a share of the mission that evens out the UEs' efficiencies.
//!
//! Every start ends in the same tail ([`finish`]): the phases aligned to each slot's Bob, the
//! verifier's check of every constraint, and [`PlanError::StartBreaks`] naming the first one
//! broken.

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::links;
use crate::los;
use crate::plan::Slot;
use crate::planner::blocks::beam;
use crate::planner::covert_cap::capped_p_a;
use crate::planner::error::PlanError;
use crate::scene::{Craft, Scene};
use crate::settings::SolverSettings;
use crate::verify;
use circles::initial_powers;

pub mod circles;
pub mod routes;
pub mod tours;
pub mod warm;
pub mod windows;

/// A way to make an initial point.
pub trait Start: Sync {
    /// What the start is, for the plan's record and the progress lines.
    fn label(&self) -> String;
    /// Whether the schedule is IFTR's random draw (E13) rather than a tour's phases.
    fn random_schedule(&self) -> bool {
        false
    }
    /// The start's slots: trajectories, schedule and powers, before the common tail.
    fn slots(&self, scene: &Scene, solver: &SolverSettings) -> Result<Vec<Slot>, PlanError>;
}

/// One initial point, or why it could not be made.
pub struct Initial {
    pub label: String,
    pub slots: Result<Vec<Slot>, PlanError>,
    /// Whether the schedule is IFTR's random draw (E13) rather than a tour's phases.
    pub random_schedule: bool,
}

/// Makes `start`'s initial point through the common tail.
pub fn make(scene: &Scene, solver: &SolverSettings, start: &dyn Start) -> Initial {
    let label = start.label();
    let slots = start.slots(scene, solver).and_then(|s| finish(scene, solver, &label, s));
    Initial { label, slots, random_schedule: start.random_schedule() }
}

/// The tail every start shares: phases aligned to each slot's Bob, then every constraint
/// checked as the verifier checks it; the first one broken is the error.
pub fn finish(
    scene: &Scene,
    solver: &SolverSettings,
    label: &str,
    mut slots: Vec<Slot>,
) -> Result<Vec<Slot>, PlanError> {
    beam::align(scene, &mut slots);
    let check = verify::check_slots(scene, solver, &slots);
    let broken = check.failures().next().map(|c| PlanError::StartBreaks {
        start: label.to_string(),
        constraint: c.name,
        slot: c.slot,
        relative: c.worst_relative,
    });
    match broken {
        None => Ok(slots),
        Some(e) => Err(e),
    }
}

/// IFTR's powers (E2) in every slot, p_a capped where covertness needs it (0 where the slot
/// cannot serve its Bob): the powers of every tour.
pub fn powers_at_cap(scene: &Scene, solver: &SolverSettings, slots: &mut [Slot]) {
    let (p_a0, p_j0) = initial_powers(scene);
    for s in slots {
        let cap = circles::serving_cap(scene, solver, &s.q_r(), &s.q_j(), s.ue);
        s.p_j_hat = p_j0;
        s.p_a = p_a0.min(capped_p_a(solver, cap, p_j0));
    }
}

/// Window tours planned from among buildings, beyond the `count` starts asked for (the
/// classic tours keep their places: where a city leaves room, one of them may still win).
pub const WINDOW_STARTS: usize = 2;

/// `count` starts: the circles (or the flyable lap or hover of [`circles`]), then the classic
/// tours; among buildings, with up to [`WINDOW_STARTS`] window tours after the circles.
pub fn initial_points(scene: &Scene, solver: &SolverSettings, count: usize) -> Result<Vec<Initial>, PlanError> {
    link_budget(scene)?;
    // The starts are made in still air (within the wind's reserve): tours whose tracking
    // program counts the propulsion in a mean wind bend toward the cheap airspeeds, and the
    // blocks, which plan the wind, do not climb out of them (docs/TWIN.md, "Wind").
    let calm = scene.design_wind.map(|_| scene.in_still_air());
    let scene = calm.as_ref().unwrap_or(scene);
    let mut out = Vec::with_capacity(count + WINDOW_STARTS);
    out.push(circles::first(scene, solver));
    if count > 1 && scene.ues.len() > 1 {
        // Candidates that cannot be flown (tracks that cannot be kept D_s apart, say) are
        // skipped: twice as many are made (in parallel), the first that fly are kept, in
        // order.
        let windows: Vec<Box<dyn Start>> = if scene.buildings.is_empty() {
            Vec::new()
        } else {
            windows::tours(scene, solver, 4 * WINDOW_STARTS)
                .into_iter()
                .map(|t| Box::new(t) as Box<dyn Start>)
                .collect()
        };
        let best = best_positions(scene);
        let central = central_jammer(scene, &best);
        let tours: Vec<Box<dyn Start>> = (0..2 * (count - 1))
            .map(|variant| Box::new(tours::Tour::variant(scene, &best, central, variant)) as Box<dyn Start>)
            .collect();
        for (group, keep, by_worth) in [(windows, WINDOW_STARTS, true), (tours, count - 1, false)] {
            let made: Vec<Initial> = group.par_iter().map(|s| make(scene, solver, s.as_ref())).collect();
            let (mut good, bad): (Vec<Initial>, Vec<Initial>) = made.into_iter().partition(|s| s.slots.is_ok());
            if by_worth {
                // The window tours worth most first (a stable sort: ties keep their order),
                // each start's mAEE computed once.
                let mut worth: Vec<(f64, Initial)> = good
                    .into_iter()
                    .map(|s| {
                        (
                            s.slots
                                .as_ref()
                                .map_or(0.0, |x| crate::plan::metrics(scene, solver.objective_over, x).maee),
                            s,
                        )
                    })
                    .collect();
                worth.sort_by(|a, b| b.0.total_cmp(&a.0));
                good = worth.into_iter().map(|(_, s)| s).collect();
            }
            out.extend(good.into_iter().chain(bad).take(keep));
        }
    }
    Ok(out)
}

/// Refuses a scene whose Bob can carry no rate wherever the UIRS flies: the best SNR of
/// some UE, at p_a^max with the IRS aligned and no jamming, over the zone at the UIRS's
/// altitude, below −120 dB (a rate under a bit per second per GHz and per 10⁶ s).
fn link_budget(scene: &Scene) -> Result<(), PlanError> {
    let l2 = scene.irs.aligned_gain();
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
            let mut by: Vec<usize> = spots
                .iter()
                .filter_map(|q| {
                    los::blocker(&scene.buildings, &scene.ap, q).or_else(|| los::blocker(&scene.buildings, q, q_k))
                })
                .collect();
            by.sort_unstable();
            by.dedup();
            return Err(PlanError::Unreachable { ue: k, altitude_m: z, buildings: by });
        }
        let snr = scene.power.p_a_max_w * l2 * best / scene.radio.noise_w;
        if !(snr >= 1e-12) {
            return Err(PlanError::WeakLink {
                ue: k,
                snr_db: 10.0 * snr.log10(),
                p_a_max_w: scene.power.p_a_max_w,
                elements: scene.irs.elements(),
                noise_dbm: scene.radio.noise_dbm,
            });
        }
    }
    Ok(())
}

/// Both UAVs hovering, as the local point of the first tracking program.
pub fn hover_slots(scene: &Scene) -> Vec<Slot> {
    let (q_r, v_r) = circles::hover(scene, &scene.uirs);
    let (q_j, v_j) = circles::hover(scene, &scene.ucj);
    (0..scene.slots)
        .map(|i| Slot {
            ue: 0,
            p_a: 0.0,
            p_j_hat: 0.0,
            q_r: q_r[i].into(),
            v_r: v_r[i].into(),
            q_j: q_j[i].into(),
            v_j: v_j[i].into(),
            irs_phases: Vec::new(),
        })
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
    crate::windows::sinr_at_cap(scene, k, &links::cascaded_gains(scene, q_r), &links::jam_gains(scene, q_j), p_j)
}

/// Whether a UAV's body may be at `q` (outside every building, grown by its radius).
fn flyable(scene: &Scene, craft: Craft, q: &Vector3<f64>) -> bool {
    let uav = scene.uav(craft);
    scene.buildings.iter().all(|b| !b.contains(q, uav.body_radius_m + 0.5 * uav.body_height_m))
}

/// Points of the zone on a square grid of `step_m`, at altitude `z`.
fn grid(scene: &Scene, z: f64, step_m: f64) -> Vec<Vector3<f64>> {
    crate::windows::zone_grid(scene, step_m).into_iter().map(|p| Vector3::new(p.x, p.y, z)).collect()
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
    let cascaded: Vec<Vec<f64>> = gr.par_iter().map(|q| links::cascaded_gains(scene, q)).collect();
    let jam: Vec<Vec<f64>> = gj.par_iter().map(|q| links::jam_gains(scene, q)).collect();
    // Every UE's best coarse pair in one pass over the pairs (each UIRS place on its own
    // thread), every Bob's cap from the pair's least two Willie caps: O(places²·K).
    let per_place: Vec<Vec<(usize, usize, f64)>> = cascaded
        .par_iter()
        .enumerate()
        .map(|(i, c)| {
            let mut best = vec![(0usize, 0usize, f64::NEG_INFINITY); k];
            for (j, g) in jam.iter().enumerate() {
                if (gr[i] - gj[j]).norm() < apart {
                    continue;
                }
                let caps = links::Caps::of(scene, c, g);
                for (b, at) in best.iter_mut().enumerate() {
                    let s = crate::windows::sinr_under(scene, b, caps.of_bob(b), c, g, p_j);
                    if s > at.2 {
                        *at = (i, j, s);
                    }
                }
            }
            best
        })
        .collect();
    (0..k)
        .into_par_iter()
        .map(|b| {
            let best =
                per_place
                    .iter()
                    .map(|p| p[b])
                    .fold((0usize, 0usize, f64::NEG_INFINITY), |a, x| if x.2 > a.2 { x } else { a });
            let (mut q_r, mut q_j, mut sinr) = (gr[best.0], gj[best.1], best.2);
            // Refine one UAV at a time on grids about the current best.
            for scale in [coarse / 4.0, coarse / 16.0] {
                for craft in [Craft::Uirs, Craft::Ucj, Craft::Uirs, Craft::Ucj] {
                    let centre = if craft == Craft::Uirs { q_r } else { q_j };
                    for di in -4..=4 {
                        for dj in -4..=4 {
                            let c = centre + Vector3::new(di as f64 * scale, dj as f64 * scale, 0.0);
                            if scene.horizontal_distance_from_ap(&c) > scene.zone_radius_m * (1.0 - 1e-9)
                                || !flyable(scene, craft, &c)
                            {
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
/// Each UE's cascaded gains from its best UIRS place are computed once, and a place's worst
/// UE stops being sought once it falls below the best place's so far (it cannot win):
/// O(places·K) gains, not O(places·K²).
pub fn central_jammer(scene: &Scene, best: &[Best]) -> Vector3<f64> {
    let (_, p_j) = initial_powers(scene);
    let apart = 2.0 * scene.safety_distance_m;
    let step = (scene.zone_radius_m / 40.0).max(1.0);
    let cascaded: Vec<Vec<f64>> = best.par_iter().map(|b| links::cascaded_gains(scene, &b.q_r)).collect();
    let mut winner = (scene.ucj.start, f64::NEG_INFINITY);
    for q in grid(scene, scene.ucj.start.z, step).into_iter().filter(|q| flyable(scene, Craft::Ucj, q)) {
        let jam = links::jam_gains(scene, &q);
        let mut worst = f64::INFINITY;
        for (k, b) in best.iter().enumerate() {
            let s = if (b.q_r - q).norm() < apart {
                0.0
            } else {
                crate::windows::sinr_at_cap(scene, k, &cascaded[k], &jam, p_j)
            };
            worst = worst.min(s);
            if worst < winner.1 {
                break;
            }
        }
        if worst > winner.1 {
            winner = (q, worst);
        }
    }
    winner.0
}
