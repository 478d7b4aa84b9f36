//! The one start of a re-plan: the plan in force for the leg's slots, flown from where the
//! UAVs are. Each UAV tracks the plan's positions under the leg's flight constraints (its
//! first slot where it will be, E1 from the velocity it flies in at, the mission's end), and
//! each slot keeps its Bob and its powers, p_a capped where covertness at the tracked
//! positions needs it. From the state the plan expected, the start is the plan itself.

use super::tours::Tour;
use super::Start;
use crate::plan::Slot;
use crate::planner::covert_cap::capped_p_a;
use crate::planner::error::PlanError;
use crate::scene::{Craft, Scene};
use crate::settings::SolverSettings;

/// Weight of the propulsion against the tracking distance: small, so that the track is the
/// plan wherever the plan can be flown, and still some, which bounds the propulsion
/// epigraph's variables.
const ENERGY_WEIGHT: f64 = 0.05;

pub struct Warm {
    in_force: Vec<Slot>,
}

impl Warm {
    /// The start from `in_force`, the plan in force for the leg's slots.
    pub fn new(in_force: Vec<Slot>) -> Warm {
        Warm { in_force }
    }
}

impl Start for Warm {
    fn label(&self) -> String {
        "the plan in force".into()
    }

    fn slots(&self, scene: &Scene, solver: &SolverSettings) -> Result<Vec<Slot>, PlanError> {
        let plan = &self.in_force;
        if plan.len() != scene.slots {
            return Err(PlanError::StartBreaks {
                start: self.label(),
                constraint: "slot count",
                slot: None,
                relative: f64::INFINITY,
            });
        }
        // Where the UAVs are where the plan has them, the plan itself.
        if crate::verify::check_slots(scene, solver, plan).passed {
            return Ok(plan.clone());
        }
        let targets = Craft::BOTH.map(|c| plan.iter().map(|s| s.position(c)).collect());
        let tour = Tour::new(self.label(), plan.iter().map(|s| s.ue).collect(), targets, ENERGY_WEIGHT);
        // The plan's velocities linearise the induced power; where clarabel cannot solve
        // that, hovering's (as the tours).
        let mut slots =
            tour.fly(scene, solver, plan).or_else(|_| tour.fly(scene, solver, &super::hover_slots(scene)))?;
        for (s, was) in slots.iter_mut().zip(plan) {
            let cap = super::circles::serving_cap(scene, solver, &s.q_r(), &s.q_j(), s.ue);
            s.p_j_hat = was.p_j_hat;
            s.p_a = was.p_a.min(capped_p_a(solver, cap, was.p_j_hat));
        }
        Ok(slots)
    }
}
