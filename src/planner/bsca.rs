//! The outer BSCA loop (Algorithm 4), run from several initial points in parallel.
//!
//! From each start the scheme's blocks run in order; a block's proposal is kept only under the
//! one acceptance rule ([`sca::accept`]), and the loop stops when an iteration's fractional
//! gain falls below ε_o. The best start's plan wins (ties to the lower index), so the result
//! does not depend on how many threads ran the starts. Observers see every step, tagged with
//! its start.

use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;

use super::blocks;
use super::error::PlanError;
use super::sca;
use super::starts;
use crate::plan::{metrics, BlockRun, Iteration, Metrics, Plan, Scheme, Slot, StartRun};
use crate::scene::Scene;
use crate::settings::BlockForm;

/// What the loop reports; `start` is the index of the initial point.
#[derive(Debug, Clone)]
pub enum Event<'a> {
    /// Before any work: what is about to be planned (the initial points can take a while on a
    /// large scene, and a user should see something at once).
    Preparing { starts: usize, ues: usize, slots: usize },
    Start { start: usize, starts: usize, label: &'a str, scheme: Scheme, initial: &'a Metrics },
    BlockDone { start: usize, iteration: usize, run: &'a BlockRun },
    IterationDone { start: usize, iteration: &'a Iteration },
    StartDone { start: usize, result: &'a StartRun },
    Finished(&'a Plan),
}

/// Watches the loop (progress bars, logging); never changes it. Starts run on several
/// threads, so an observer is shared between them.
pub trait Observer: Send {
    fn observe(&mut self, event: &Event<'_>);
}

/// Plans `scene` with `scheme`: the BSCA from each of the scene's starts (IFTR: the circles
/// only), the best verified plan kept.
pub fn plan(scene: &Scene, scheme: Scheme, observers: &mut [&mut dyn Observer]) -> Result<Plan, PlanError> {
    let clock = Instant::now();
    // TD keeps the initial schedule and powers by definition: its trajectory blocks are the
    // paper's, whose powers are fixed, whatever the settings say.
    let td_scene;
    let scene = if scheme == Scheme::Td && scene.solver.blocks != BlockForm::Paper {
        let mut s = scene.clone();
        s.solver.blocks = BlockForm::Paper;
        td_scene = s;
        &td_scene
    } else {
        scene
    };
    let observers = Mutex::new(observers);
    let notify = |e: Event<'_>| {
        let mut obs = observers.lock().unwrap_or_else(|p| p.into_inner());
        for o in obs.iter_mut() {
            o.observe(&e);
        }
    };
    // Every UE needs a slot of its own, or mAEE (a minimum over the UEs) is 0 whatever the
    // plan: say so before any work.
    if scene.slots < scene.ues.len() {
        return Err(PlanError::TooFewSlots { slots: scene.slots, ues: scene.ues.len() });
    }
    let count = if scheme == Scheme::Iftr { 1 } else { scene.solver.starts };
    notify(Event::Preparing { starts: count, ues: scene.ues.len(), slots: scene.slots });
    let initial = starts::initial_points(scene, count)?;
    let total = initial.len();
    type Outcome = Result<(Vec<Slot>, Vec<Iteration>, Metrics), PlanError>;
    let runs: Vec<(StartRun, Outcome)> = initial
        .into_par_iter()
        .with_max_len(1) // one start per job: starts differ in length, let idle threads steal
        .enumerate()
        .map(|(index, start)| {
            let t0 = Instant::now();
            let result = start.slots.and_then(|slots| {
                let m = metrics(scene, &slots);
                notify(Event::Start { start: index, starts: total, label: &start.label, scheme, initial: &m });
                run_from(scene, scheme, slots, start.random_schedule, index, &notify).map(|r| (m, r))
            });
            let (initial_maee, outcome, error) = match result {
                Ok((m0, r)) => (Some(m0.maee), Ok(r), None),
                Err(e) => (None, Err(e.clone()), Some(e.to_string())),
            };
            let history = outcome.as_ref().ok().map(|r| &r.1);
            let run = StartRun {
                index,
                label: start.label,
                initial_maee,
                maee: outcome.as_ref().ok().map(|r| r.2.maee),
                error,
                outer_iterations: history.map_or(0, |h| h.len() - 1),
                wall_s: t0.elapsed().as_secs_f64(),
                solver_s: history.map_or(0.0, |h| h.iter().map(Iteration::solver_s).sum()),
                conic_solves: history.map_or(0, |h| h.iter().map(Iteration::conic_solves).sum()),
                ipm_iterations: history.map_or(0, |h| h.iter().map(Iteration::ipm_iterations).sum()),
            };
            notify(Event::StartDone { start: index, result: &run });
            (run, outcome)
        })
        .collect();

    // The best start, ties to the lower index; every start's plan passed the acceptance rule.
    let best = runs
        .iter()
        .enumerate()
        .filter_map(|(i, (_, r))| r.as_ref().ok().map(|r| (i, r.2.maee)))
        .fold(None, |acc: Option<(usize, f64)>, (i, v)| match acc {
            Some((_, best)) if best >= v => acc,
            _ => Some((i, v)),
        });
    let (starts_record, mut outcomes): (Vec<StartRun>, Vec<_>) = runs.into_iter().unzip();
    let Some((winner, _)) = best else {
        // Every start failed: the first one's reason is the plan's.
        let first = outcomes.into_iter().find_map(Result::err).unwrap_or_else(|| PlanError::Start("no start".into()));
        return Err(if total == 1 { first } else { PlanError::AllStarts { count: total, first: Box::new(first) } });
    };
    let (slots, history, metrics) = outcomes.swap_remove(winner).expect("the winner has a plan");
    let plan = Plan {
        format: crate::plan::PLAN_FORMAT,
        scene: scene.name.clone(),
        scene_fingerprint: scene.fingerprint(),
        scene_inputs: scene.plan_inputs(),
        scheme,
        epsilon: scene.epsilon,
        slot_s: scene.slot_s,
        slots,
        history,
        metrics,
        solver: scene.solver,
        start: winner,
        starts: starts_record,
        wall_s: clock.elapsed().as_secs_f64(),
    };
    notify(Event::Finished(&plan));
    Ok(plan)
}

/// The BSCA from one initial point: the final slots, the history and the true metrics.
pub fn run_from(
    scene: &Scene,
    scheme: Scheme,
    mut slots: Vec<Slot>,
    random_schedule: bool,
    start: usize,
    notify: &(impl Fn(Event<'_>) + Sync),
) -> Result<(Vec<Slot>, Vec<Iteration>, Metrics), PlanError> {
    let mut current = metrics(scene, &slots);
    let mut history = vec![iteration_record(0, &current, Vec::new(), &slots)];
    let blocks: Vec<Box<dyn blocks::Block>> = scheme.blocks(&scene.solver, random_schedule).into_iter().map(blocks::of_kind).collect();
    let iterations = if blocks.is_empty() { 0 } else { scene.solver.max_outer_iterations };
    for it in 1..=iterations {
        let before = current.maee;
        let mut runs = Vec::with_capacity(blocks.len());
        for block in &blocks {
            let t0 = Instant::now();
            let (proposal, outcome) = block.propose(scene, &slots)?;
            let kept = sca::accept(scene, current.maee, &proposal);
            if let Some(m) = kept {
                slots = proposal;
                current = m;
            }
            let run = BlockRun {
                block: block.kind(),
                accepted: kept.is_some(),
                termination: outcome.termination,
                wall_s: t0.elapsed().as_secs_f64(),
                solver_s: outcome.solver_s,
                conic_solves: outcome.solves,
                ipm_iterations: outcome.ipm_iterations,
                inexact_solves: outcome.inexact,
                sca_steps: outcome.steps.len(),
                maee: current.maee,
                beam: outcome.beam,
            };
            notify(Event::BlockDone { start, iteration: it, run: &run });
            runs.push(run);
        }
        let record = iteration_record(it, &current, runs, &slots);
        notify(Event::IterationDone { start, iteration: &record });
        history.push(record);
        if sca::relative_gain(before, current.maee) < scene.solver.outer_tolerance {
            break;
        }
    }
    Ok((slots, history, current))
}

fn iteration_record(iteration: usize, m: &Metrics, blocks: Vec<BlockRun>, slots: &[Slot]) -> Iteration {
    Iteration {
        iteration,
        maee: m.maee,
        mact_bps: m.mact_bps,
        apc_w: m.apc_w,
        blocks,
        q_r: slots.iter().map(|s| s.q_r).collect(),
        q_j: slots.iter().map(|s| s.q_j).collect(),
    }
}
