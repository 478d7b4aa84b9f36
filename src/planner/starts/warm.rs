//! The one start of a re-plan: the plan in force for the leg's slots, flown from where the
//! UAVs are. Each UAV in turn is brought as near the plan's positions as the leg's flight
//! constraints allow (its first slot where it will be, E1 from the velocity it flies in at,
//! the mission's end, C3 linearised at the plan), and each slot keeps its Bob and its powers,
//! p_a capped where covertness at the new positions needs it. From the state the plan
//! expected, the start is the plan itself.

use nalgebra::Vector3;

use super::Start;
use crate::conic::{Affine, Program};
use crate::plan::Slot;
use crate::planner::blocks::flight;
use crate::planner::covert_cap::capped_p_a;
use crate::planner::error::PlanError;
use crate::scene::{Craft, Scene};
use crate::settings::SolverSettings;

/// Weight of the propulsion (per 100 W and slot) against the distance from the plan (per
/// 100 m): a tie-break that bounds the propulsion epigraph's variables, not a goal.
const ENERGY_WEIGHT: f64 = 1e-4;

pub struct Warm {
    in_force: Vec<Slot>,
    label: &'static str,
}

impl Warm {
    /// The start from `in_force`, the plan in force for the leg's slots.
    pub fn new(in_force: Vec<Slot>) -> Warm {
        Warm { in_force, label: "the plan in force" }
    }

    /// The start from a coarser grid's plan lifted onto this one ([`crate::planner::coarse::lift`]).
    pub fn lifted(slots: Vec<Slot>) -> Warm {
        Warm { in_force: slots, label: "the coarser grid's plan" }
    }
}

impl Start for Warm {
    fn label(&self) -> String {
        self.label.into()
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
        if crate::verify::check_slots(scene, solver, plan).passed {
            return Ok(plan.clone());
        }
        let mut slots = plan.clone();
        for craft in Craft::BOTH {
            slots = track(scene, solver, &slots, plan, craft).map_err(|problem| PlanError::TourTracking {
                tour: self.label(),
                craft,
                problem,
            })?;
        }
        for (s, was) in slots.iter_mut().zip(plan) {
            let cap = super::circles::serving_cap(scene, solver, &s.q_r(), &s.q_j(), s.ue);
            s.p_j_hat = was.p_j_hat;
            s.p_a = was.p_a.min(capped_p_a(solver, cap, was.p_j_hat));
        }
        Ok(slots)
    }
}

/// `craft`'s track nearest the plan's positions: the least Euclidean norm of all its slots'
/// offsets together (one cone: the per-slot distances of a track that rejoins the plan sit at
/// their cones' apex, where clarabel stalls), under the leg's flight constraints with the
/// other UAV where `slots` has it.
fn track(
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    plan: &[Slot],
    craft: Craft,
) -> Result<Vec<Slot>, String> {
    let mut prog = Program::new();
    let around: Vec<Vector3<f64>> = plan.iter().map(|s| s.position(craft)).collect();
    let f = flight::flight_with(&mut prog, scene, solver, slots, craft, 4.0 * scene.zone_radius_m, true, Some(&around));
    let offsets: Vec<Affine> =
        (0..slots.len()).flat_map(|i| flight::offset_scaled(&f.q(i), &around[i]).into_iter().take(2)).collect();
    let distance = prog.var();
    prog.soc(distance, offsets);
    let energy = f.g.iter().fold(Affine::constant(0.0), |sum, g| sum + g.clone() * ENERGY_WEIGHT);
    prog.maximize(-(Affine::from(distance) + energy));
    let sol = prog.solve(&solver.limits()).map_err(|e| e.to_string())?;
    // A solve short of full accuracy can end far outside a nearly infeasible program's limits
    // (the first slot pinned where C3 or E1 leave it no way on): no track.
    if sol.stats.almost {
        return Err("clarabel reached only reduced accuracy: the leg's first slot may leave no flyable way on".into());
    }
    Ok(flight::with_trajectory(scene, slots, craft, &f, &sol))
}
