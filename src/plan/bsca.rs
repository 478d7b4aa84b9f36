//! The outer BSCA loop (Algorithm 4): runs the scheme's blocks in order, keeps a block's
//! proposal only if the true mAEE does not decrease, stops when an iteration's fractional
//! gain falls below ε_o, and reports every step to observers.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::scene::Craft;
use super::{init, metrics, power, schedule, trajectory, BlockTimes, InnerStep, Iteration, Metrics, Plan, PlanError, Scheme, Slot};
use crate::scene::Scene;

/// A block of variables (Section III's sub-problems).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Block {
    Schedule,
    Power,
    Ucj,
    Uirs,
}

impl std::fmt::Display for Block {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Block::Schedule => "scheduling (P1)",
            Block::Power => "power (P2)",
            Block::Ucj => "UCJ trajectory (P4)",
            Block::Uirs => "UIRS trajectory (P5)",
        })
    }
}

/// What the loop reports.
#[derive(Debug, Clone)]
pub enum Event<'a> {
    Start { scheme: Scheme, initial: &'a Metrics },
    BlockDone { iteration: usize, block: Block, maee: f64, accepted: bool, wall_s: f64, steps: &'a [InnerStep] },
    IterationDone(&'a Iteration),
    Finished(&'a Plan),
}

/// Watches the loop (progress bars, logging); never changes it.
pub trait Observer {
    fn observe(&mut self, event: &Event<'_>);
}

/// Plans `scene` with `scheme`.
pub fn plan(scene: &Scene, scheme: Scheme, observers: &mut [&mut dyn Observer]) -> Result<Plan, PlanError> {
    let start = Instant::now();
    let mut notify = |e: Event<'_>| {
        for o in observers.iter_mut() {
            o.observe(&e);
        }
    };
    let mut slots = init::initial_slots(scene)?;
    let mut current = metrics(scene, &slots);
    notify(Event::Start { scheme, initial: &current });
    let mut history = vec![iteration_record(0, &current, Vec::new(), BlockTimes::default(), &slots)];
    let blocks = scheme.blocks();
    for it in 1..=if blocks.is_empty() { 0 } else { scene.solver.max_outer_iterations } {
        let before = current.maee;
        let mut times = BlockTimes::default();
        let mut accepted = Vec::new();
        for &block in blocks {
            let t0 = Instant::now();
            let (proposal, outcome) = match block {
                Block::Schedule => schedule::optimise(scene, &slots)?,
                Block::Power => power::optimise(scene, &slots)?,
                Block::Ucj => trajectory::optimise(scene, &slots, Craft::Ucj)?,
                Block::Uirs => trajectory::optimise(scene, &slots, Craft::Uirs)?,
            };
            let m = metrics(scene, &proposal);
            let feasible = super::verify::check_slots(scene, &proposal).worst_relative() <= super::STEP_TOLERANCE;
            let keep = feasible && m.maee >= current.maee;
            if keep {
                slots = proposal;
                current = m;
                accepted.push(block);
            }
            let wall = t0.elapsed().as_secs_f64();
            match block {
                Block::Schedule => times.schedule_s += wall,
                Block::Power => times.power_s += wall,
                Block::Ucj => {
                    times.ucj_s += wall;
                    times.ucj_steps += outcome.steps.len();
                }
                Block::Uirs => {
                    times.uirs_s += wall;
                    times.uirs_steps += outcome.steps.len();
                }
            }
            times.solver_s += outcome.solver_s;
            times.conic_solves += outcome.solves;
            notify(Event::BlockDone { iteration: it, block, maee: current.maee, accepted: keep, wall_s: wall, steps: &outcome.steps });
        }
        let record = iteration_record(it, &current, accepted, times, &slots);
        notify(Event::IterationDone(&record));
        history.push(record);
        let gain = (current.maee - before) / before.abs().max(f64::MIN_POSITIVE);
        if gain < scene.solver.outer_tolerance {
            break;
        }
    }
    let plan = Plan {
        scene: scene.name.clone(),
        scheme,
        epsilon: scene.epsilon,
        slot_s: scene.slot_s,
        slots,
        history,
        metrics: current,
        wall_s: start.elapsed().as_secs_f64(),
    };
    notify(Event::Finished(&plan));
    Ok(plan)
}

fn iteration_record(iteration: usize, m: &Metrics, accepted: Vec<Block>, times: BlockTimes, slots: &[Slot]) -> Iteration {
    Iteration {
        iteration,
        maee: m.maee,
        mact_bps: m.mact_bps,
        apc_w: m.apc_w,
        accepted,
        times,
        q_r: slots.iter().map(|s| s.q_r).collect(),
        q_j: slots.iter().map(|s| s.q_j).collect(),
    }
}
