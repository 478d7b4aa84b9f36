//! The BSCA's blocks, one file each behind one [`Block`] trait: scheduling (P1.1), power (P2),
//! Appendix A's joint scheduling–power (P̃3.1), the beam (P3: aligned, or the SDR of
//! Algorithm 1), and the trajectories (P4, P5: the paper's forms and the joint ones), with
//! the flight constraints the trajectory programs share.

pub mod beam;
pub mod bilinear;
pub mod flight;
pub mod power;
pub mod schedule;
pub mod schedule_power;
#[cfg(feature = "sdr")]
pub mod sdr;
pub mod trajectory;
pub mod trajectory_joint;
pub mod trajectory_paper;

use crate::plan::{BlockKind, Slot};
use crate::planner::error::PlanError;
use crate::planner::sca::Outcome;
use crate::scene::Scene;
use crate::settings::SolverSettings;

/// One block of the BSCA: from the current slots, its sub-problem solved with the other
/// blocks' variables fixed. The driver ([`crate::planner::bsca`]) judges the proposal.
pub trait Block: Send + Sync {
    /// What the plan's history calls it.
    fn kind(&self) -> BlockKind;
    /// The proposal, and what its solves cost and how they ended.
    fn propose(
        &self,
        scene: &Scene,
        solver: &SolverSettings,
        slots: &[Slot],
    ) -> Result<(Vec<Slot>, Outcome), PlanError>;
}
