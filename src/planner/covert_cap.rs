//! The covert cap as every block takes it: p_a at the cap less the covert slack, and the gains a
//! scheduling block judges a UE by.

use crate::links::{Judging, SlotGains};
use crate::plan::Slot;
use crate::scene::Scene;

/// p_a at the covert cap `cap`·p̂_j, less the scene's covert slack.
pub fn capped_p_a(scene: &Scene, cap: f64, p_j_hat: f64) -> f64 {
    cap * p_j_hat * (1.0 - scene.solver.covert_slack)
}

/// The gains a scheduling block judges UE `ue` by in slot `s`: the slot's own phases for
/// its Bob (those of the beam block, where it ran), the phases aligned to any other UE (as
/// they will be if it is scheduled).
pub fn gains_toward(scene: &Scene, s: &Slot, ue: usize) -> SlotGains {
    if ue == s.ue {
        SlotGains::with_phases(scene, &s.q_r(), &s.q_j(), &s.irs_phases, Judging::planned(scene))
    } else {
        SlotGains::aligned(scene, &s.q_r(), &s.q_j(), ue, Judging::planned(scene))
    }
}

