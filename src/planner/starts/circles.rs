//! The initial feasible point, IFTR (errata E2, E11, E13): both UAVs fly one lap of a circle
//! about the AP through its start (the paper's starts give E11's radii, 100 m and 80 m), each
//! slot's Bob is drawn uniformly among the UEs that are covert at the initial powers, and
//! every UE gets slots, lowering p_a where it must.

use nalgebra::Vector3;
use rand::seq::IndexedRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::{make, Initial, Start};
use crate::links::{Judging, SlotGains};
use crate::plan::Slot;
use crate::planner::covert_cap::capped_p_a;
use crate::planner::error::PlanError;
use crate::scene::{Scene, Uav};
use crate::settings::SolverSettings;

/// Samples the lap through the UAV's start: N points with q[0] = q[N−1] = start,
/// v[n] = (q[n+1] − q[n])/δt and v[N−1] = v[0] (the lap repeats).
///
/// The paper's lap is the circle about the AP through the start (its radius the start's
/// horizontal distance from the AP: the paper scene's starts give E11's 100 m and 80 m). Where
/// that lap is too long or too tight to fly in T at v_max and a_max, the lap is the largest
/// flyable circle through the start whose centre lies toward the AP (inside the first circle,
/// so inside the zone).
pub fn circle(scene: &Scene, uav: &Uav) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let n = scene.slots;
    let rel = uav.start.xy() - scene.ap.xy();
    let distance = rel.norm();
    let radius = distance.min(flyable_radius(scene, uav));
    let (centre, phase0) = if distance > 0.0 {
        let centre = uav.start.xy() - rel * (radius / distance);
        (centre, rel.y.atan2(rel.x))
    } else {
        (scene.ap.xy(), 0.0)
    };
    let q: Vec<Vector3<f64>> = (0..n)
        .map(|i| {
            if i == n - 1 || radius == 0.0 {
                return uav.start;
            }
            let a = phase0 + 2.0 * std::f64::consts::PI * i as f64 / (n - 1) as f64;
            Vector3::new(centre.x + radius * a.cos(), centre.y + radius * a.sin(), uav.start.z)
        })
        .collect();
    let mut v: Vec<Vector3<f64>> = (0..n - 1).map(|i| (q[i + 1] - q[i]) / scene.slot_s).collect();
    v.push(v[0]);
    (q, v)
}

/// The largest radius of a one-lap circle of N − 1 chords that keeps ‖v‖ ≤ v_max and
/// ‖Δv‖ ≤ a_max·δt, with a margin of 1 %.
fn flyable_radius(scene: &Scene, uav: &Uav) -> f64 {
    let chords = (scene.slots.max(2) - 1) as f64;
    // A chord of a circle of radius r is 2r·sin(π/chords) long and the velocity turns by
    // 2π/chords per slot, so ‖Δv‖ = 2‖v‖sin(π/chords).
    let half_turn = (std::f64::consts::PI / chords).sin();
    let max_speed = uav.plan_v_max_mps().min(uav.plan_a_max_mps2() * scene.slot_s / (2.0 * half_turn));
    0.99 * max_speed * scene.slot_s / (2.0 * half_turn)
}

/// Both UAVs hover at their starts for the whole mission: always flyable, and C3 holds
/// because the starts are D_s apart.
pub fn hover(scene: &Scene, uav: &Uav) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    (vec![uav.start; scene.slots], vec![Vector3::zeros(); scene.slots])
}

/// IFTR per-slot powers (erratum E2), capped by the per-slot limits.
pub fn initial_powers(scene: &Scene) -> (f64, f64) {
    let n = scene.slots as f64;
    let p_a = (scene.power.p_total_w / (4.0 * n)).min(scene.power.p_a_max_w);
    let p_j = crate::windows::initial_p_j(scene);
    (p_a, p_j)
}

/// The initial feasible point: the laps of [`circle`], or hovering where the two laps
/// together break a flight constraint (say, C3 where shrunken laps cross).
pub fn initial_slots(scene: &Scene, solver: &SolverSettings) -> Result<Vec<Slot>, PlanError> {
    first(scene, solver).slots
}

/// The initial feasible point and what its trajectories are (`circles` or `hover`).
pub fn initial_point(scene: &Scene, solver: &SolverSettings) -> Result<(String, Vec<Slot>), PlanError> {
    let start = first(scene, solver);
    start.slots.map(|s| (start.label, s))
}

/// The first start: the circles, or hovering where they break a constraint.
pub fn first(scene: &Scene, solver: &SolverSettings) -> Initial {
    let laps = make(scene, solver, &Circles);
    match laps.slots {
        Err(PlanError::StartBreaks { .. }) => make(scene, solver, &Hover),
        _ => laps,
    }
}

/// Both UAVs fly one lap of [`circle`] (IFTR's trajectories).
pub struct Circles;

/// Both UAVs hover at their starts ([`hover`]): always flyable.
pub struct Hover;

impl Start for Circles {
    fn label(&self) -> String {
        "circles".into()
    }
    fn random_schedule(&self) -> bool {
        true
    }
    fn slots(&self, scene: &Scene, solver: &SolverSettings) -> Result<Vec<Slot>, PlanError> {
        on_paths(scene, solver, &circle(scene, &scene.uirs), &circle(scene, &scene.ucj))
    }
}

impl Start for Hover {
    fn label(&self) -> String {
        "hover".into()
    }
    fn random_schedule(&self) -> bool {
        true
    }
    fn slots(&self, scene: &Scene, solver: &SolverSettings) -> Result<Vec<Slot>, PlanError> {
        on_paths(scene, solver, &hover(scene, &scene.uirs), &hover(scene, &scene.ucj))
    }
}

type Path = (Vec<Vector3<f64>>, Vec<Vector3<f64>>);

/// IFTR's schedule and powers (E2, E13) on given trajectories (the tail aligns and checks).
fn on_paths(scene: &Scene, solver: &SolverSettings, uirs: &Path, ucj: &Path) -> Result<Vec<Slot>, PlanError> {
    let n = scene.slots;
    let k = scene.ues.len();
    let (p_a0, p_j0) = initial_powers(scene);
    let (q_r, v_r) = uirs;
    let (q_j, v_j) = ucj;
    let mut rng = ChaCha8Rng::seed_from_u64(solver.seed);

    // cap[n][k]: the largest p_a/p̂_j that keeps Bob k covert in slot n; 0 where a building
    // blocks his path (the slot could carry him nothing).
    let caps: Vec<Vec<f64>> = (0..n).into_par_iter().map(|i| serving_caps(scene, solver, &q_r[i], &q_j[i])).collect();
    let ratio0 = p_a0 / p_j0;
    let mut slots = Vec::with_capacity(n);
    for i in 0..n {
        let feasible: Vec<usize> = (0..k).filter(|&b| caps[i][b] >= ratio0).collect();
        // Where nobody is covert at the initial ratio, serve the easiest UE at lower p_a.
        let (ue, p_a) = match feasible.choose(&mut rng) {
            Some(&b) => (b, p_a0),
            None => {
                let b = (0..k).max_by(|&x, &y| caps[i][x].total_cmp(&caps[i][y])).unwrap_or(0);
                (b, capped_p_a(solver, caps[i][b], p_j0))
            }
        };
        slots.push(Slot {
            ue,
            p_a,
            p_j_hat: p_j0,
            q_r: q_r[i].into(),
            v_r: v_r[i].into(),
            q_j: q_j[i].into(),
            v_j: v_j[i].into(),
            irs_phases: Vec::new(),
        });
    }

    // Every UE gets at least ⌈N/(2K)⌉ slots: a UE with none would make mAEE = 0, and from 0
    // the max-min SCA has nothing to climb (E13). It takes the slots where it is easiest to
    // hide, from UEs that keep at least as many.
    let quota = n.div_ceil(2 * k).max(1);
    for b in 0..k {
        let have = slots.iter().filter(|s| s.ue == b).count();
        if have >= quota {
            continue;
        }
        let mut order: Vec<usize> = (0..n).filter(|&i| slots[i].ue != b).collect();
        order.sort_by(|&x, &y| caps[y][b].total_cmp(&caps[x][b]));
        let mut need = quota - have;
        for i in order {
            if need == 0 {
                break;
            }
            let owner = slots[i].ue;
            if slots.iter().filter(|s| s.ue == owner).count() <= quota {
                continue;
            }
            slots[i].ue = b;
            slots[i].p_a = slots[i].p_a.min(capped_p_a(solver, caps[i][b], p_j0));
            need -= 1;
        }
        if need > 0 {
            return Err(PlanError::Starved { ue: b, quota });
        }
    }
    // With buildings a slot may have to transmit nothing (p_a = 0): the blocks then move the
    // UAVs out of the shadows and raise the power.
    for (i, s) in slots.iter().enumerate().filter(|_| scene.buildings.is_empty()) {
        if !(s.p_a > 0.0) {
            return Err(PlanError::Uncovert { slot: i, ue: s.ue });
        }
    }
    Ok(slots)
}

/// [`serving_cap`] for every Bob at once ([`SlotGains::serving_caps_aligned`]).
pub fn serving_caps(scene: &Scene, solver: &SolverSettings, q_r: &Vector3<f64>, q_j: &Vector3<f64>) -> Vec<f64> {
    SlotGains::serving_caps_aligned(scene, q_r, q_j, Judging::planned(scene, solver))
}

/// The covert cap on p_a/p̂_j of a slot with Bob `bob`, the IRS aligned to him, or 0 where a
/// building blocks AP→UIRS→Bob (no power helps him there).
pub fn serving_cap(scene: &Scene, solver: &SolverSettings, q_r: &Vector3<f64>, q_j: &Vector3<f64>, bob: usize) -> f64 {
    let g = SlotGains::aligned(scene, q_r, q_j, bob, Judging::planned(scene, solver));
    if g.cascaded[bob] > 0.0 {
        g.covert_cap(scene, bob)
    } else {
        0.0
    }
}
