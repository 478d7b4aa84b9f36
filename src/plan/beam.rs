//! Sub-problem III. In closed form: co-phase every IRS path toward the slot's Bob
//! (eq. `IRSbeamforming_opt`, ρ_l = 1, ω = 0), which every block does for its own proposal.
//! With `beam = "sdr"` also a block of its own: the SDR and rank-penalty SCA of Algorithm 1
//! ([`super::sdr`], built with the `sdr` feature).

use serde::{Deserialize, Serialize};

use super::sca::Outcome;
#[cfg(not(feature = "sdr"))]
use super::Block;
use super::{PlanError, Slot};
use crate::scene::Scene;

/// Aligns every slot's phases to its scheduled UE at its UIRS position.
pub fn align(scene: &Scene, slots: &mut [Slot]) {
    let lambda = scene.radio.propagation.wavelength_m;
    for s in slots {
        s.irs_phases = scene.irs.aligned_phases(&scene.ap, &s.q_r(), &scene.ues[s.ue], lambda);
    }
}

/// How a slot's phases were obtained by the beam block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Extraction {
    /// The top eigenvector of a rank-one solution (gap below the tolerance).
    Eigenvector,
    /// The best Gaussian randomisation: the rank penalty did not close the gap.
    Randomisation,
    /// The aligned phases: no candidate of the relaxation did better on the slot's objective.
    Aligned,
}

/// One slot's outcome of the beam block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BeamSlot {
    pub slot: usize,
    /// λ_{L−1}/λ_L of the last relaxed solution (0 for an exactly rank-one W); None where
    /// the relaxation could not be solved (the slot kept the aligned phases).
    pub gap: Option<f64>,
    /// Rank-penalty steps after the first relaxation.
    pub steps: usize,
    pub extraction: Extraction,
    /// Bob's array gain |e_kᴴΦe_a|² with the chosen phases, and the relaxation's value of it.
    pub bob_gain: f64,
    pub sdr_bob_gain: Option<f64>,
    /// The first relaxation's value of the slot's objective: an upper bound on it.
    pub sdr_objective: Option<f64>,
    /// The slot's objective (Bob's gain, or with the exact leakage its ratio to the largest
    /// weighted leakage) for the chosen phases and for the aligned ones.
    pub objective: f64,
    pub aligned_objective: f64,
}

/// The beam block: Algorithm 1 for every slot, then the powers for the new phases.
pub fn optimise(scene: &Scene, slots: &[Slot]) -> Result<(Vec<Slot>, Outcome), PlanError> {
    #[cfg(feature = "sdr")]
    {
        super::sdr::optimise(scene, slots)
    }
    #[cfg(not(feature = "sdr"))]
    {
        let _ = (scene, slots);
        Err(PlanError::Block { block: Block::Beam, slot: None, problem: "this build has no SDR: rebuild with the default `sdr` feature (needs libopenblas-dev)".into() })
    }
}
