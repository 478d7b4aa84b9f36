//! Sub-problems IV and V as blocks: the UCJ's and the UIRS's trajectory by Algorithm 2 or 3,
//! each step the paper's (P4.2)/(P5.2) with the powers fixed ([`super::trajectory_paper`]) or
//! the joint form that also moves both log-powers ([`super::trajectory_joint`]), as
//! `solver.blocks` says; the SCA loop with its trust region is [`crate::planner::sca::run`].

use super::{flight, trajectory_joint, trajectory_paper, Block};
use crate::conic::SolveStats;
use crate::plan::{BlockKind, Slot};
use crate::planner::error::PlanError;
use crate::planner::sca::{self, Failed, Loop, Outcome, TrustRegion};
use crate::scene::{Craft, Scene};
use crate::settings::{BlockForm, SolverSettings};

/// The trajectory block of one UAV.
pub struct Trajectory(pub Craft);

impl Block for Trajectory {
    fn kind(&self) -> BlockKind {
        BlockKind::trajectory(self.0)
    }

    fn propose(
        &self,
        scene: &Scene,
        solver: &SolverSettings,
        slots: &[Slot],
    ) -> Result<(Vec<Slot>, Outcome), PlanError> {
        optimise(scene, solver, slots, self.0)
    }
}

/// Algorithm 2 (UCJ) or 3 (UIRS), or their joint forms: SCA steps until the true mAEE
/// changes by less than the scene's tolerance.
pub fn optimise(
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    craft: Craft,
) -> Result<(Vec<Slot>, Outcome), PlanError> {
    let tolerance = match craft {
        Craft::Uirs => solver.uirs_tolerance,
        Craft::Ucj => solver.ucj_tolerance,
    };
    let how = Loop { trust: Some(TrustRegion::of(&solver.trust)), tolerance, max_steps: solver.max_inner_iterations };
    Ok(sca::run(scene, solver, slots, how, |current, trust| sca_step(scene, solver, current, craft, trust)))
}

/// One convex step of the scene's trajectory block at the local point `slots`: the
/// candidate slots, unchecked, with p_a dropped to the cap where the solver's tolerance left
/// a covertness row short (by ~10⁻⁸; restrictive, and the true mAEE check that follows sees
/// the cost). The steps themselves return their raw solutions.
pub fn sca_step(
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    craft: Craft,
    trust_m: f64,
) -> Result<(Vec<Slot>, SolveStats), Failed> {
    let (mut out, stats) = match solver.blocks {
        BlockForm::Paper => trajectory_paper::step(scene, solver, slots, craft, trust_m),
        BlockForm::Joint => trajectory_joint::step(scene, solver, slots, craft, trust_m),
    }?;
    flight::clip_to_covert_cap(scene, solver, &mut out);
    Ok((out, stats))
}
