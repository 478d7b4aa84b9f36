//! Sub-problem III in closed form: co-phase every IRS path toward the slot's Bob
//! (eq. `IRSbeamforming_opt`, ρ_l = 1, ω = 0). The SDR of (P3.2.1) is not implemented.

use super::Slot;
use crate::scene::Scene;

/// Aligns every slot's phases to its scheduled UE at its UIRS position.
pub fn align(scene: &Scene, slots: &mut [Slot]) {
    let lambda = scene.radio.propagation.wavelength_m;
    for s in slots {
        s.irs_phases = scene.irs.aligned_phases(&scene.ap, &s.q_r(), &scene.ues[s.ue], lambda);
    }
}
