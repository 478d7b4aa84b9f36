//! The initial feasible point, IFTR (errata E2, E11, E13): both UAVs fly one lap of a circle
//! about the AP through its start (the paper's starts give E11's radii, 100 m and 80 m), each
//! slot's Bob is drawn uniformly among the UEs that are covert at the initial powers, and
//! every UE gets slots, lowering p_a where it must.

use nalgebra::Vector3;
use rand::seq::IndexedRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{beam, PlanError, Slot};
use crate::links::SlotGains;
use crate::scene::{Scene, Uav};
use crate::summary::initial_powers;

/// Samples the circle through the UAV's start about the AP: N points with q[0] = q[N−1] =
/// start, v[n] = (q[n+1] − q[n])/δt and v[N−1] = v[0] (the lap repeats).
///
/// The start fixes the circle: its radius is the start's horizontal distance from the AP.
/// The paper scene's starts lie at 100 m and 80 m, E11's radii.
pub fn circle(scene: &Scene, uav: &Uav) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let n = scene.slots;
    let rel = uav.start.xy() - scene.ap.xy();
    let radius = rel.norm();
    let phase0 = rel.y.atan2(rel.x);
    let q: Vec<Vector3<f64>> = (0..n)
        .map(|i| {
            if i == n - 1 || radius == 0.0 {
                return uav.start;
            }
            let a = phase0 + 2.0 * std::f64::consts::PI * i as f64 / (n - 1) as f64;
            Vector3::new(scene.ap.x + radius * a.cos(), scene.ap.y + radius * a.sin(), uav.start.z)
        })
        .collect();
    let mut v: Vec<Vector3<f64>> = (0..n - 1).map(|i| (q[i + 1] - q[i]) / scene.slot_s).collect();
    v.push(v[0]);
    (q, v)
}

/// The initial feasible point.
pub fn initial_slots(scene: &Scene) -> Result<Vec<Slot>, PlanError> {
    let n = scene.slots;
    let k = scene.ues.len();
    let (p_a0, p_j0) = initial_powers(scene);
    let (q_r, v_r) = circle(scene, &scene.uirs);
    let (q_j, v_j) = circle(scene, &scene.ucj);
    let mut rng = ChaCha8Rng::seed_from_u64(scene.solver.seed);

    // cap[n][k]: the largest p_a/p̂_j that keeps Bob k covert in slot n.
    let caps: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..k)
                .map(|b| SlotGains::aligned(scene, &q_r[i], &q_j[i], b).covert_cap(scene, b))
                .collect()
        })
        .collect();
    let ratio0 = p_a0 / p_j0;
    let mut slots = Vec::with_capacity(n);
    for i in 0..n {
        let feasible: Vec<usize> = (0..k).filter(|&b| caps[i][b] >= ratio0).collect();
        // Where nobody is covert at the initial ratio, serve the easiest UE at lower p_a.
        let (ue, p_a) = match feasible.choose(&mut rng) {
            Some(&b) => (b, p_a0),
            None => {
                let b = (0..k).max_by(|&x, &y| caps[i][x].total_cmp(&caps[i][y])).unwrap_or(0);
                (b, super::capped_p_a(caps[i][b], p_j0))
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
            slots[i].p_a = slots[i].p_a.min(super::capped_p_a(caps[i][b], p_j0));
            need -= 1;
        }
        if need > 0 {
            return Err(PlanError::Infeasible(format!("UE {b} cannot be given {quota} slots of the initial point")));
        }
    }
    for (i, s) in slots.iter().enumerate() {
        if !(s.p_a > 0.0) {
            return Err(PlanError::Infeasible(format!(
                "slot {i}: UE {} cannot be served covertly at any positive AP power from the initial trajectories",
                s.ue
            )));
        }
    }
    beam::align(scene, &mut slots);
    // The circles themselves must be flyable and safe; say which constraint they break.
    let check = super::verify::check_slots(scene, &slots);
    if let Some(c) = check.failures().next() {
        return Err(PlanError::Infeasible(format!(
            "the initial circles through the UAV starts break `{}` (slot {}, {:.3e} relative): one lap per mission must respect it",
            c.name,
            c.slot.map_or("-".into(), |s| s.to_string()),
            c.worst_relative
        )));
    }
    Ok(slots)
}

