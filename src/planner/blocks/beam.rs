//! Sub-problem III. In closed form: co-phase every IRS path toward the slot's Bob
//! (eq. `IRSbeamforming_opt`, ρ_l = 1, ω = 0), which every block does for its own proposal.
//! With `beam = "sdr"` also a block of its own: the SDR and rank-penalty SCA of Algorithm 1
//! ([`super::sdr`], built with the `sdr` feature).

use crate::plan::Slot;
use crate::scene::Scene;
#[cfg(not(feature = "sdr"))]
use {
    super::Block,
    crate::plan::BlockKind,
    crate::planner::error::{BlockProblem, PlanError},
    crate::planner::sca::Outcome,
    crate::settings::SolverSettings,
};

/// Aligns every slot's phases to its scheduled UE at its UIRS position.
pub fn align(scene: &Scene, slots: &mut [Slot]) {
    let lambda = scene.radio.propagation.wavelength_m;
    for s in slots {
        s.irs_phases = scene.irs.aligned_phases(&scene.ap, &s.q_r(), &scene.ues[s.ue], lambda);
    }
}

/// The beam block in a build without the `sdr` feature: it refuses, saying how to get it
/// (the block itself is [`super::sdr::Beam`]).
#[cfg(not(feature = "sdr"))]
pub struct NoSdr;

#[cfg(not(feature = "sdr"))]
impl Block for NoSdr {
    fn kind(&self) -> BlockKind {
        BlockKind::Beam
    }

    fn propose(&self, _: &Scene, _: &SolverSettings, _: &[Slot]) -> Result<(Vec<Slot>, Outcome), PlanError> {
        Err(PlanError::Block {
            block: BlockKind::Beam,
            slot: None,
            problem: BlockProblem::Unavailable("this build has no SDR: rebuild with the default `sdr` feature"),
        })
    }
}
