//! One slot's links as flown: the plan's IRS phases at the flown UIRS positions, the exact
//! array factor toward every UE, and no power on a link a building blocks (the one model of
//! [`crate::links`] and [`crate::los`]), at the slot instant and averaged over the slot's
//! window as a radiometer integrates it.

use nalgebra::Vector3;

use super::flight::Flight;
use crate::links::{trapezoid, Judging, PathPoint, SlotAverage, SlotGains};
use crate::plan::Slot;
use crate::scene::Scene;

/// Gains at the flown positions of the slot instant, with blocked links zeroed and listed
/// (no margin: the twin's positions are the truth).
pub fn flown_gains(scene: &Scene, slot: &Slot, q_r: &Vector3<f64>, q_j: &Vector3<f64>) -> SlotGains {
    SlotGains::with_phases(scene, q_r, q_j, &slot.irs_phases, Judging::NOMINAL)
}

/// Both UAVs as flown over slot `n`'s window [t_n − δt/2, t_n + δt/2] (the plan's path runs
/// through the neighbouring midpoints at its ends): every physics step inside it and the
/// plan's own instants of the slot, interpolated between steps, with trapezoid weights.
/// Before the mission the UAVs hover at their starts.
pub fn flown_path(scene: &Scene, flight: &Flight, n: usize) -> Vec<PathPoint> {
    let h = flight.step_s;
    let t_n = scene.slot_time(n);
    let (t0, t1) = (t_n - 0.5 * scene.slot_s, t_n + 0.5 * scene.slot_s);
    let last = flight.time_s.len() - 1;
    let at = |t: f64| -> (Vector3<f64>, Vector3<f64>) {
        let x = (t / h).clamp(0.0, last as f64);
        let i = (x.floor() as usize).min(last);
        let j = (i + 1).min(last);
        let f = x - i as f64;
        let lerp = |a: [f64; 3], b: [f64; 3]| Vector3::from(a) * (1.0 - f) + Vector3::from(b) * f;
        (lerp(flight.uirs[i].q, flight.uirs[j].q), lerp(flight.ucj[i].q, flight.ucj[j].q))
    };
    // The instants the plan counts the slot at (the scene's `slot_samples`, which verify's C7s
    // takes too), so that a shadow's edge inside the window falls between the same instants
    // as planned, and every physics step between them.
    let samples = scene.simulation.slot_samples.max(2);
    let mut times: Vec<f64> = (0..samples).map(|i| t0 + (t1 - t0) * i as f64 / (samples - 1) as f64).collect();
    let mut k = (t0 / h).floor() as i64 + 1;
    while (k as f64) * h < t1 - 1e-9 * h {
        let t = k as f64 * h;
        if t > t0 + 1e-9 * h {
            times.push(t);
        }
        k += 1;
    }
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * h);
    let weights = trapezoid(&times);
    times
        .iter()
        .zip(weights)
        .map(|(&t, weight)| {
            let (q_r, q_j) = at(t);
            PathPoint { weight, q_r, q_j }
        })
        .collect()
}

/// The slot's mean gains over its flown window ([`flown_path`]).
pub fn flown_average(scene: &Scene, slot: &Slot, flight: &Flight, n: usize) -> SlotAverage {
    SlotAverage::over(scene, &slot.irs_phases, slot.ue, &flown_path(scene, flight, n))
}
