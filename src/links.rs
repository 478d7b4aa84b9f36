//! The links of one slot for given UAV positions: the gains every stage evaluates with the
//! same formulas (planner, verifier, twin).

use nalgebra::Vector3;
use serde::Serialize;

use crate::model::{BobLink, WillieLink};
use crate::scene::Scene;
use crate::settings::Covertness;

/// Power gains toward every UE in one slot.
#[derive(Debug, Clone, Serialize)]
pub struct SlotGains {
    /// |h̃_ark|²: the cascaded gain before the array factor.
    pub cascaded: Vec<f64>,
    /// |e_kᴴΦe_a|² with the slot's phases (L² at the UE they are aligned to).
    pub array: Vec<f64>,
    /// g_jk: UCJ → UE.
    pub jam: Vec<f64>,
}

impl SlotGains {
    /// Gains with the IRS co-phased toward `bob` (eq. `IRSbeamforming_opt`).
    pub fn aligned(scene: &Scene, q_r: &Vector3<f64>, q_j: &Vector3<f64>, bob: usize) -> SlotGains {
        let lambda = scene.radio.propagation.wavelength_m;
        let phases = scene.irs.aligned_phases(&scene.ap, q_r, &scene.ues[bob], lambda);
        SlotGains::with_phases(scene, q_r, q_j, &phases)
    }

    /// Gains for explicit IRS phases.
    pub fn with_phases(scene: &Scene, q_r: &Vector3<f64>, q_j: &Vector3<f64>, phases: &[f64]) -> SlotGains {
        let prop = &scene.radio.propagation;
        let lambda = prop.wavelength_m;
        SlotGains {
            cascaded: scene.ues.iter().map(|q_k| prop.cascaded_gain_via(&scene.ap, q_r, q_k)).collect(),
            array: scene.ues.iter().map(|q_k| scene.irs.array_gain(phases, &scene.ap, q_r, q_k, lambda)).collect(),
            jam: scene.ues.iter().map(|q_k| prop.direct_gain_between(q_j, q_k)).collect(),
        }
    }

    /// Bob's link at powers (p_a, p̂_j).
    pub fn bob(&self, scene: &Scene, bob: usize, p_a: f64, p_j_hat: f64) -> BobLink {
        BobLink {
            signal_w: p_a * self.cascaded[bob] * self.array[bob],
            jam_peak_w: p_j_hat * self.jam[bob],
            noise_w: scene.radio.noise_w,
        }
    }

    /// Willie m's link with the exact array factor (what the twin evaluates).
    pub fn willie_exact(&self, scene: &Scene, m: usize, p_a: f64, p_j_hat: f64) -> WillieLink {
        WillieLink {
            signal_w: p_a * self.cascaded[m] * self.array[m],
            jam_peak_w: p_j_hat * self.jam[m],
            noise_w: scene.radio.noise_w,
        }
    }

    /// Willie m's link with the planner's conservative L² bound on the array factor
    /// (erratum E12, constraint C7~).
    pub fn willie_bound(&self, scene: &Scene, m: usize, p_a: f64, p_j_hat: f64) -> WillieLink {
        let l = scene.irs.elements() as f64;
        WillieLink {
            signal_w: p_a * self.cascaded[m] * l * l,
            jam_peak_w: p_j_hat * self.jam[m],
            noise_w: scene.radio.noise_w,
        }
    }

    /// The IRS leakage toward Willie m that the covertness constraint takes: L² (C7~) or,
    /// with `solver.covertness = "exact"`, the array factor of these phases.
    pub fn leakage(&self, scene: &Scene, m: usize) -> f64 {
        match scene.solver.covertness {
            Covertness::Bound => scene.irs.max_array_gain(),
            Covertness::Exact => self.array[m],
        }
    }

    /// The largest p_a/p̂_j that keeps every Willie's ζ* ≥ 1 − ε with Bob `bob` (erratum
    /// E8): ε·min_m g_jm / (A_m |h̃_arm|²), A_m the [`SlotGains::leakage`] (L² under the
    /// planner's bound, C7~). Infinite with no Willie.
    pub fn covert_cap(&self, scene: &Scene, bob: usize) -> f64 {
        (0..self.cascaded.len())
            .filter(|&m| m != bob)
            .map(|m| scene.epsilon * self.jam[m] / (self.leakage(scene, m) * self.cascaded[m]))
            .fold(f64::INFINITY, f64::min)
    }
}

/// The covert cap under the L² bound from the cascaded gains |h̃_arm|² and jamming gains g_jm
/// alone (no phases needed), for searches over many positions; never above the exact cap.
pub fn covert_cap(scene: &Scene, bob: usize, cascaded: &[f64], jam: &[f64]) -> f64 {
    let l2 = scene.irs.max_array_gain();
    (0..cascaded.len())
        .filter(|&m| m != bob)
        .map(|m| scene.epsilon * jam[m] / (l2 * cascaded[m]))
        .fold(f64::INFINITY, f64::min)
}
