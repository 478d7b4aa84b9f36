//! Bob's beam drift within a slot, as the blocks' rate models take it.
//!
//! Under `objective_over = "slot_mean"` a slot's rate is Bob's mean over the slot's planned
//! path with its phases held, while every block models his rate at the waypoint with the beam
//! aligned there. The blocks take his gain times a factor η (the gain that gives the waypoint
//! formula the slot's mean rate), computed at the local point, so that their models are tight
//! there; the acceptance rule judges every step with the true mean.

use nalgebra::Vector3;

use crate::links::{mean_bob_rate, PathPoint};
use crate::plan::{slot_path, Slot};
use crate::scene::Scene;
use crate::settings::{ObjectiveOver, SolverSettings};

/// η for UE `bob` in slot `n` of `slots` with `phases` (the slot's own, or aligned to `bob`
/// where a block weighs serving him): R^lb = W log2(1 + p_a G η / I) at the slot's powers
/// equals his mean R^lb over the slot's path. 1 under `objective_over = "waypoint"`, in a slot
/// that transmits nothing, and where the waypoint gives him nothing (the blocks see no rate
/// there whatever η is).
pub fn factor(scene: &Scene, solver: &SolverSettings, slots: &[Slot], n: usize, bob: usize, phases: &[f64]) -> f64 {
    let s = &slots[n];
    if solver.objective_over == ObjectiveOver::Waypoint || s.p_a <= 0.0 || bob >= scene.ues.len() {
        return 1.0;
    }
    let rate = |path: &[PathPoint]| mean_bob_rate(scene, phases, bob, path, s.p_a, s.p_j_hat);
    let at = |q_r: Vector3<f64>, q_j: Vector3<f64>| [PathPoint { weight: 1.0, q_r, q_j }];
    let waypoint = rate(&at(s.q_r(), s.q_j()));
    let mean = rate(&slot_path(scene.velocities_before(), slots, n, scene.slot_s, scene.simulation.slot_samples));
    let to_snr = |r: f64| (r * std::f64::consts::LN_2 / scene.radio.bandwidth_hz).exp_m1();
    if waypoint > 0.0 && mean > 0.0 {
        (to_snr(mean) / to_snr(waypoint)).clamp(LEAST, MOST)
    } else {
        1.0
    }
}

/// The range η is kept in. The beam's drift only lowers Bob's gain, and the path losses move
/// his mean by their second order (below 1 % at the scenes' speeds); beyond `MOST` the slot's
/// mean differs from its waypoint by a link that changes state within it (the UCJ hidden
/// from Bob for part of the slot, a shadow's edge), which no gain factor models: a factor of
/// 10³ on Bob's gain left the power program no progress (clarabel's InsufficientProgress)
/// on a campus draw.
const LEAST: f64 = 1e-3;
const MOST: f64 = 1.05;

/// η of slot `n`'s own Bob with its own phases.
pub fn of_slot(scene: &Scene, solver: &SolverSettings, slots: &[Slot], n: usize) -> f64 {
    factor(scene, solver, slots, n, slots[n].ue, &slots[n].irs_phases)
}
