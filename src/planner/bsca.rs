//! The outer BSCA loop (Algorithm 4), run from several initial points in parallel.
//!
//! From each start the scheme's blocks run in order; a block's proposal is kept only under the
//! one acceptance rule ([`sca::accept`]), and the loop stops when an iteration's fractional
//! gain falls below ε_o. The best start's plan wins (ties to the lower index), so the result
//! does not depend on how many threads ran the starts. Observers see every step, tagged with
//! its start.

use std::sync::Mutex;
use std::time::Instant;

use super::blocks;
use super::coarse;
use super::error::PlanError;
use super::moves;
use super::sca;
use super::starts;
use crate::plan::{metrics, BlockKind, BlockRun, CoarseLevel, Iteration, Metrics, Plan, Scheme, Slot, StartRun};
use crate::scene::{Craft, Scene};
use crate::settings::{BlockForm, SolverSettings};

/// What the loop reports; `start` is the index of the initial point.
#[derive(Debug, Clone)]
pub enum Event<'a> {
    /// Before any work: what is about to be planned (the initial points can take a while on a
    /// large scene, and a user should see something at once).
    Preparing {
        starts: usize,
        ues: usize,
        slots: usize,
    },
    Start {
        start: usize,
        starts: usize,
        label: &'a str,
        scheme: Scheme,
        initial: &'a Metrics,
    },
    /// A block begins (a long one says nothing else until it is done).
    BlockBegin {
        start: usize,
        iteration: usize,
        block: BlockKind,
    },
    BlockDone {
        start: usize,
        iteration: usize,
        run: &'a BlockRun,
    },
    IterationDone {
        start: usize,
        iteration: &'a Iteration,
    },
    /// A start ended; `error` is why, where it failed (`result.error` holds its message).
    StartDone {
        start: usize,
        result: &'a StartRun,
        error: Option<&'a PlanError>,
    },
    Finished(&'a Plan),
}

/// Watches the loop (progress bars, logging); never changes it. Starts run on several
/// threads, so an observer is shared between them.
pub trait Observer: Send {
    fn observe(&mut self, event: &Event<'_>);
}

/// Most (slot, UE) pairs a plan may have; beyond, it is refused at once rather than run for
/// an hour (docs/notes/2026-12-25-results-notebook.md, "Large scenes", measures the sizes on either side).
pub const MAX_PAIRS: usize = 250_000;

/// Plans `scene` with `scheme` as `solver` says: the BSCA from each of the starts (IFTR: the
/// circles only), the best verified plan kept; in the open field, first on the coarser grids
/// of [`coarse::grids`], each grid's plan lifted onto the next as its one start. Where a lift
/// cannot start (or its BSCA fails), that grid is planned from its own starts.
pub fn plan(
    scene: &Scene,
    solver: &SolverSettings,
    scheme: Scheme,
    observers: &mut [&mut dyn Observer],
) -> Result<Plan, PlanError> {
    let clock = Instant::now();
    let open_field = scene.buildings_near_zone(near_reach_m(scene, solver)).is_empty();
    let grids = coarse::grids(scene, solver, scheme, open_field);
    let (&first, mut finer) = grids.split_first().expect("the mission's grid");
    let mut levels = Vec::new();
    let mut plan = match plan_from(&coarse::on_grid(scene, first), solver, scheme, None, observers) {
        Ok(p) => p,
        Err(e) if first < scene.slots => {
            // No plan on the coarsest grid: the mission's own grid from its own starts.
            levels.push(CoarseLevel {
                slots: first,
                start: String::new(),
                outer_iterations: 0,
                maee: 0.0,
                wall_s: clock.elapsed().as_secs_f64(),
                lift_error: Some(format!("no plan on this grid: {e}")),
            });
            finer = &[];
            plan_from(scene, solver, scheme, None, observers)?
        }
        Err(e) => return Err(e),
    };
    for &slots in finer {
        let grid = coarse::on_grid(scene, slots);
        let lifted = coarse::lift(plan.slot_s, &plan.slots, &grid);
        let start = starts::warm::Warm::lifted(lifted);
        let mut level = CoarseLevel {
            slots: plan.slots.len(),
            start: plan.starts.get(plan.start).map(|s| s.label.clone()).unwrap_or_default(),
            outer_iterations: plan.history.len(),
            maee: plan.metrics.maee,
            wall_s: plan.wall_s,
            lift_error: None,
        };
        plan = match plan_from(&grid, solver, scheme, Some(start), observers) {
            Ok(p) => p,
            Err(e) => {
                level.lift_error = Some(e.to_string());
                plan_from(&grid, solver, scheme, None, observers)?
            }
        };
        levels.push(level);
    }
    plan.coarse = levels;
    plan.wall_s = clock.elapsed().as_secs_f64();
    finished(plan, observers)
}

/// Tells the observers the plan is done, and gives it back.
fn finished(plan: Plan, observers: &mut [&mut dyn Observer]) -> Result<Plan, PlanError> {
    for o in observers.iter_mut() {
        o.observe(&Event::Finished(&plan));
    }
    Ok(plan)
}

/// Re-plans a leg of a mission in flight (`scene.leg`) from one start: `in_force`, the plan
/// in force for the leg's slots, tracked from where the UAVs are ([`starts::warm`]), then the
/// scheme's blocks as [`plan`] runs them.
pub fn replan(
    scene: &Scene,
    solver: &SolverSettings,
    scheme: Scheme,
    in_force: &[Slot],
    observers: &mut [&mut dyn Observer],
) -> Result<Plan, PlanError> {
    let start = starts::warm::Warm::new(in_force.to_vec());
    let plan = plan_from(scene, solver, scheme, Some(start), observers)?;
    finished(plan, observers)
}

fn plan_from(
    scene: &Scene,
    solver: &SolverSettings,
    scheme: Scheme,
    warm: Option<starts::warm::Warm>,
    observers: &mut [&mut dyn Observer],
) -> Result<Plan, PlanError> {
    let clock = Instant::now();
    // TD keeps the initial schedule and powers by definition: its trajectory blocks are the
    // paper's, whose powers are fixed, whatever the settings say.
    let solver = &match scheme {
        Scheme::Td => SolverSettings { blocks: BlockForm::Paper, ..*solver },
        _ => *solver,
    };
    // A building that cannot touch the mission (outside the zone by more than any position
    // the planner judges) costs every line-of-sight test, shadow and program row its time:
    // the planner plans without it. The plan is the whole scene's (its fingerprint), and
    // verify, on the whole scene, has the last word.
    let whole = scene;
    let near = scene.buildings_near_zone(near_reach_m(scene, solver));
    let culled;
    let scene = if near.len() < whole.buildings.len() {
        culled = Scene { buildings: near.iter().map(|&i| whole.buildings[i]).collect(), ..whole.clone() };
        &culled
    } else {
        whole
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
    if scene.slots < scene.ues.len() && scene.leg.is_none() {
        return Err(PlanError::TooFewSlots { slots: scene.slots, ues: scene.ues.len() });
    }
    if scheme != Scheme::Iftr && scene.slots * scene.ues.len() > MAX_PAIRS {
        return Err(PlanError::TooLarge { slots: scene.slots, ues: scene.ues.len(), limit: MAX_PAIRS });
    }
    let count = if scheme == Scheme::Iftr || warm.is_some() { 1 } else { solver.starts };
    notify(Event::Preparing { starts: count, ues: scene.ues.len(), slots: scene.slots });
    let initial = match warm {
        None => starts::initial_points(scene, solver, count).map_err(|e| e.renumbered(&near))?,
        Some(start) => vec![starts::make(scene, solver, &start)],
    };
    let total = initial.len();
    let mut runs: Vec<Run> = initial
        .into_iter()
        .enumerate()
        .map(|(index, start)| {
            let run = Run::new(scene, solver, scheme, start, index);
            if let Some(m) = &run.current {
                notify(Event::Start { start: index, starts: total, label: &run.label, scheme, initial: m });
            } else {
                notify(Event::StartDone { start: index, result: &run.record(), error: run.error.as_ref() });
            }
            run
        })
        .collect();
    // The starts go an outer iteration at a time, all together, so that the race (below) sees
    // each start at the same iteration whatever the threads did: the plan is the same on any
    // number of threads.
    for it in 1..=solver.max_outer_iterations {
        if it == 1 && solver.race {
            first_iteration(&mut runs, scene, solver, &notify);
        } else {
            iterate_all(&mut runs, scene, solver, it, &notify);
        }
        if runs.iter().all(|r| r.done) {
            break;
        }
        race(&mut runs, solver, it, &notify);
    }

    // The best start with a plan, ties to the lower index; every start's plan passed the
    // acceptance rule.
    let starts_record: Vec<StartRun> = runs.iter().map(Run::record).collect();
    let Some(winner) = best(&runs) else {
        // Every start failed: the first one's reason is the plan's.
        let first = runs.into_iter().find_map(|r| r.error).unwrap_or(PlanError::NoStart);
        let first = first.renumbered(&near);
        return Err(if total == 1 { first } else { PlanError::AllStarts { count: total, first: Box::new(first) } });
    };
    let won = runs.swap_remove(winner);
    let (slots, history, metrics) = (won.slots, won.history, won.current.expect("the winner has a plan"));
    let plan = Plan {
        format: crate::plan::PLAN_FORMAT,
        scene: whole.name.clone(),
        scene_fingerprint: whole.fingerprint(),
        scene_inputs: whole.plan_inputs(),
        scheme,
        epsilon: scene.epsilon,
        slot_s: scene.slot_s,
        slots,
        history,
        metrics,
        solver: *solver,
        start: winner,
        starts: starts_record,
        coarse: Vec::new(),
        wall_s: clock.elapsed().as_secs_f64(),
    };
    Ok(plan)
}

/// How far beyond the zone a building may still touch the mission: every position the
/// planner judges (the slot's reach, the position margin), the bodies, and room to spare.
fn near_reach_m(scene: &Scene, solver: &SolverSettings) -> f64 {
    const SLACK_M: f64 = 10.0;
    let body = [&scene.uirs, &scene.ucj].iter().map(|u| u.body_radius_m + u.body_height_m).fold(0.0, f64::max);
    scene.slot_reach_m() + solver.position_margin_m + body + SLACK_M
}

/// Outer iteration `it` of every running start, in parallel. The starts wait in one queue,
/// the longest last iteration first (index order in the first), and a thread that finishes
/// one takes the next: the threads end the iteration together as far as the starts' lengths
/// allow, where rayon's halving of the list would fix the pairs beforehand. The order changes
/// nothing but the wall time: each start's iteration is its own.
fn iterate_all<'r>(
    runs: impl IntoIterator<Item = &'r mut Run>,
    scene: &Scene,
    solver: &SolverSettings,
    it: usize,
    notify: &(impl Fn(Event<'_>) + Sync),
) {
    let mut order: Vec<&mut Run> = runs.into_iter().filter(|r| !r.done).collect();
    order.sort_by(|a, b| b.last_s.total_cmp(&a.last_s).then(a.index.cmp(&b.index)));
    let threads = rayon::current_num_threads().min(order.len());
    let queue = Mutex::new(order.into_iter());
    let next = || queue.lock().unwrap_or_else(|p| p.into_inner()).next();
    rayon::scope(|sc| {
        for _ in 0..threads {
            sc.spawn(|_| {
                while let Some(r) = next() {
                    r.iterate(scene, solver, it, notify);
                    if r.done {
                        notify(Event::StartDone { start: r.index, result: &r.record(), error: r.error.as_ref() });
                    }
                }
            });
        }
    });
}

/// The first outer iteration in two waves: the starts within [`HOPELESS`] of the best initial
/// point first, then, of the others, those the leader after that wave leaves within it. In a
/// city the window starts begin orders of magnitude above the circles and the classic tours,
/// whose iteration costs as much as the leaders' only to be stopped by the race at its end.
/// The leader is the first wave's after its iteration, so a leader that fails there stops
/// nobody. In open field every start is in the first wave (the notebook in docs/notes/, "The
/// race of the starts").
fn first_iteration(runs: &mut [Run], scene: &Scene, solver: &SolverSettings, notify: &(impl Fn(Event<'_>) + Sync)) {
    let hopeless = |r: &Run, leader: f64| r.current.as_ref().is_some_and(|m| m.maee * HOPELESS < leader);
    let best = leader(runs.iter());
    let (mut first, mut later): (Vec<&mut Run>, Vec<&mut Run>) = runs.iter_mut().partition(|r| !hopeless(r, best));
    iterate_all(first.iter_mut().map(|r| &mut **r), scene, solver, 1, notify);
    let best = leader(first.iter().chain(&later).map(|r| &**r));
    for r in later.iter_mut().filter(|r| !r.done && hopeless(r, best)) {
        r.race_out(0, notify);
    }
    iterate_all(later, scene, solver, 1, notify);
}

/// The best mAEE among `runs`' plans (−∞ where none has one).
fn leader<'r>(runs: impl Iterator<Item = &'r Run>) -> f64 {
    runs.filter_map(|r| r.current.as_ref()).map(|m| m.maee).fold(f64::NEG_INFINITY, f64::max)
}

/// The start with the best plan, ties to the lower index (None if no start has one).
fn best(runs: &[Run]) -> Option<usize> {
    runs.iter()
        .enumerate()
        .filter_map(|(i, r)| r.current.as_ref().map(|m| (i, m.maee)))
        .fold(None, |acc: Option<(usize, f64)>, (i, v)| match acc {
            Some((_, best)) if best >= v => acc,
            _ => Some((i, v)),
        })
        .map(|(i, _)| i)
}

/// How far behind the leader the race stops a start whatever its climb (a factor).
const HOPELESS: f64 = 100.0;

/// Stops, after outer iteration `it`, each running start that has slowed down and trails:
/// its last iteration gained less than `race_margin` (a fraction) and it would have to grow by
/// more than `race_margin` to reach the leader. A start still climbing fast is never stopped:
/// one far behind after its first iteration can still win after its second (paper_eps003's
/// CD does). A start below 1/[`HOPELESS`] of the leader is stopped however fast it climbs: in
/// a city the circles and the classic tours cannot climb to the window tours, and their
/// iterations cost as much as the leader's. A stopped start keeps its plan, which is valid,
/// and loses.
fn race(runs: &mut [Run], solver: &SolverSettings, it: usize, notify: &(impl Fn(Event<'_>) + Sync)) {
    if !solver.race {
        return;
    }
    let margin = solver.race_margin;
    let leader = leader(runs.iter());
    for r in runs.iter_mut().filter(|r| !r.done) {
        let [.., before, now] = &r.history[..] else { continue };
        let slowed = sca::relative_gain(before.maee, now.maee) < margin;
        if (slowed && now.maee * (1.0 + margin) < leader) || now.maee * HOPELESS < leader {
            r.race_out(it, notify);
        }
    }
}

/// One start's BSCA, an outer iteration at a time.
struct Run {
    index: usize,
    label: String,
    blocks: Vec<Box<dyn blocks::Block>>,
    slots: Vec<Slot>,
    /// The true metrics of `slots` (None where the start failed before its first plan or in
    /// its first iteration).
    current: Option<Metrics>,
    /// Iteration 0 (the initial point) and every outer iteration since.
    history: Vec<Iteration>,
    /// Converged, out of iterations, failed or stopped by the race.
    done: bool,
    raced_out: Option<usize>,
    error: Option<PlanError>,
    wall_s: f64,
    /// The wall time of its last outer iteration (0 before the first).
    last_s: f64,
}

impl Run {
    fn new(scene: &Scene, solver: &SolverSettings, scheme: Scheme, start: starts::Initial, index: usize) -> Run {
        let t0 = Instant::now();
        let (slots, current, error) = match start.slots {
            Ok(slots) => {
                let m = metrics(scene, solver.objective_over, &slots);
                (slots, Some(m), None)
            }
            Err(e) => (Vec::new(), None, Some(e)),
        };
        // A start worth 0 (some UE served in no live slot: a city's tour) schedules first, as
        // the random schedule does: from mAEE 0 a trajectory block's max–min objective is flat
        // and its acceptance ("never lower") takes any move, out of the windows too.
        let worthless = current.as_ref().is_some_and(|m| m.maee <= 0.0);
        let mut kinds = scheme.blocks(solver, start.random_schedule || worthless);
        // Among buildings JTCD ends each iteration with its move that is not local.
        if scheme == Scheme::Jtcd && moves::applies(scene) {
            kinds.push(BlockKind::Detour);
        }
        let blocks: Vec<Box<dyn blocks::Block>> = kinds.into_iter().map(block_of).collect();
        let history = current.iter().map(|m| iteration_record(0, m, Vec::new(), &slots)).collect();
        let done = error.is_some() || blocks.is_empty();
        Run {
            index,
            label: start.label,
            blocks,
            slots,
            current,
            history,
            done,
            raced_out: None,
            error,
            wall_s: t0.elapsed().as_secs_f64(),
            last_s: 0.0,
        }
    }

    /// Outer iteration `it`: every block in turn, a proposal kept under the acceptance rule;
    /// done once the gain falls below ε_o, at the last iteration, or on a block's failure. A
    /// failure in the first iteration fails the start (the blocks cannot run on this scene:
    /// the reason is the plan's if every start fails). A later one ends the start with what
    /// it has, which passed the acceptance rule: its blocks ran before, so the failure is
    /// the solver's on one point, and the start's plan still competes.
    fn iterate(&mut self, scene: &Scene, solver: &SolverSettings, it: usize, notify: &(impl Fn(Event<'_>) + Sync)) {
        let t0 = Instant::now();
        let mut current = self.current.expect("a running start has a plan");
        let before = current.maee;
        let mut runs = Vec::with_capacity(self.blocks.len());
        for block in &self.blocks {
            let t1 = Instant::now();
            notify(Event::BlockBegin { start: self.index, iteration: it, block: block.kind() });
            let (proposal, outcome) = match block.propose(scene, solver, &self.slots) {
                Ok(p) => p,
                Err(e) => {
                    self.error = Some(e);
                    break;
                }
            };
            let kept = sca::accept(scene, solver, current.maee, &proposal);
            if let Some(m) = kept {
                self.slots = proposal;
                current = m;
            }
            let run = BlockRun {
                block: block.kind(),
                accepted: kept.is_some(),
                termination: outcome.termination,
                wall_s: t1.elapsed().as_secs_f64(),
                solver_s: outcome.solver_s,
                conic_solves: outcome.solves,
                ipm_iterations: outcome.ipm_iterations,
                inexact_solves: outcome.inexact,
                sca_steps: outcome.steps.len(),
                maee: current.maee,
                beam: outcome.beam,
            };
            notify(Event::BlockDone { start: self.index, iteration: it, run: &run });
            runs.push(run);
        }
        self.last_s = t0.elapsed().as_secs_f64();
        self.wall_s += self.last_s;
        let failed = self.error.is_some();
        self.done = failed
            || sca::relative_gain(before, current.maee) < solver.outer_tolerance
            || it >= solver.max_outer_iterations;
        // A leg's one start is the plan in force, flyable as it is: a block that fails on it
        // leaves the re-plan that plan (brought onto the state), not nothing.
        if failed && it == 1 && scene.leg.is_none() {
            self.current = None;
            return;
        }
        let record = iteration_record(it, &current, runs, &self.slots);
        notify(Event::IterationDone { start: self.index, iteration: &record });
        self.history.push(record);
        self.current = Some(current);
    }

    /// Stopped by the race after outer iteration `it` (0: before the first); it keeps its plan.
    fn race_out(&mut self, it: usize, notify: &(impl Fn(Event<'_>) + Sync)) {
        self.done = true;
        self.raced_out = Some(it);
        notify(Event::StartDone { start: self.index, result: &self.record(), error: self.error.as_ref() });
    }

    fn record(&self) -> StartRun {
        let h = &self.history;
        StartRun {
            index: self.index,
            label: self.label.clone(),
            initial_maee: h.first().map(|it| it.maee),
            maee: self.current.as_ref().map(|m| m.maee),
            error: self.error.as_ref().map(ToString::to_string),
            outer_iterations: h.len().saturating_sub(1),
            raced_out: self.raced_out,
            wall_s: self.wall_s,
            solver_s: h.iter().map(Iteration::solver_s).sum(),
            conic_solves: h.iter().map(Iteration::conic_solves).sum(),
            ipm_iterations: h.iter().map(Iteration::ipm_iterations).sum(),
        }
    }
}

/// The block a plan's history names.
fn block_of(kind: BlockKind) -> Box<dyn blocks::Block> {
    use blocks::*;
    match kind {
        BlockKind::Schedule => Box::new(schedule::Schedule),
        BlockKind::Power => Box::new(power::Power),
        BlockKind::SchedulePower => Box::new(schedule_power::SchedulePower),
        #[cfg(feature = "sdr")]
        BlockKind::Beam => Box::new(sdr::Beam),
        #[cfg(not(feature = "sdr"))]
        BlockKind::Beam => Box::new(beam::NoSdr),
        BlockKind::Ucj => Box::new(trajectory::Trajectory(Craft::Ucj)),
        BlockKind::Uirs => Box::new(trajectory::Trajectory(Craft::Uirs)),
        BlockKind::Detour => Box::<moves::Detour>::default(),
    }
}

/// The BSCA from one initial point to its end (no race): the final slots, the history and
/// the true metrics.
pub fn run_from(
    scene: &Scene,
    solver: &SolverSettings,
    scheme: Scheme,
    slots: Vec<Slot>,
    random_schedule: bool,
    start: usize,
    notify: &(impl Fn(Event<'_>) + Sync),
) -> Result<(Vec<Slot>, Vec<Iteration>, Metrics), PlanError> {
    let mut run = Run::new(
        scene,
        solver,
        scheme,
        starts::Initial { label: String::new(), slots: Ok(slots), random_schedule },
        start,
    );
    for it in 1..=solver.max_outer_iterations {
        if run.done {
            break;
        }
        run.iterate(scene, solver, it, notify);
    }
    match run.error {
        Some(e) => Err(e),
        None => Ok((run.slots, run.history, run.current.expect("a plan"))),
    }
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

#[cfg(test)]
mod tests {
    use std::path::Path;
    use std::sync::atomic::{AtomicUsize, Ordering};

    use super::*;
    use crate::plan::BlockKind;
    use crate::planner::error::BlockProblem;
    use crate::planner::sca::Outcome;

    /// A block that keeps the slots as they are until its `fails_at`-th call, then fails as a
    /// solve clarabel cannot finish does.
    struct Flaky {
        calls: AtomicUsize,
        fails_at: usize,
    }

    impl blocks::Block for Flaky {
        fn kind(&self) -> BlockKind {
            BlockKind::Schedule
        }
        fn propose(&self, _: &Scene, _: &SolverSettings, slots: &[Slot]) -> Result<(Vec<Slot>, Outcome), PlanError> {
            if self.calls.fetch_add(1, Ordering::SeqCst) + 1 >= self.fails_at {
                return Err(PlanError::Block {
                    block: BlockKind::Schedule,
                    slot: None,
                    problem: BlockProblem::from(crate::conic::ConicError::Status {
                        status: "InsufficientProgress".into(),
                        stats: Default::default(),
                    }),
                });
            }
            Ok((slots.to_vec(), Outcome::default()))
        }
    }

    /// A start on the small scene whose blocks are the power block, then `Flaky`.
    fn flaky_start(fails_at: usize) -> (Scene, SolverSettings, Run) {
        let (scene, solver) =
            Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/small.toml")).expect("the small scene");
        let start = starts::initial_points(&scene, &solver, 1).expect("a start").remove(0);
        let mut run = Run::new(&scene, &solver, Scheme::Cd, start, 0);
        run.blocks = vec![block_of(BlockKind::Power), Box::new(Flaky { calls: AtomicUsize::new(0), fails_at })];
        (scene, solver, run)
    }

    /// Issue 18: a block that failed in a later iteration threw away its start's plan, which
    /// had passed the acceptance rule and could be the best. Campus CD's start 3 lost its
    /// 9 171 bits/J to a scheduling solve of iteration 3 (InsufficientProgress; another start
    /// won there), and under a trial rewrite of the propulsion cones campus JTCD's leading
    /// start lost 8 258 bits/J so, and the plan fell to 5 949.
    #[test]
    fn issue_18_a_start_whose_block_fails_later_keeps_its_plan() {
        let (scene, solver, mut run) = flaky_start(2);
        let initial = run.current.as_ref().expect("an initial plan").maee;
        run.iterate(&scene, &solver, 1, &|_| ());
        assert!(!run.done && run.error.is_none());
        let after_one = run.current.as_ref().expect("a plan after iteration 1").maee;
        assert!(after_one > initial, "the power block raises mAEE: {initial} -> {after_one}");
        run.iterate(&scene, &solver, 2, &|_| ());
        assert!(run.done && run.error.is_some(), "the failure ends the start and is recorded");
        let kept = run.current.as_ref().expect("the start keeps its plan");
        assert!(kept.maee >= after_one);
        assert_eq!(
            kept.maee,
            metrics(&scene, solver.objective_over, &run.slots).maee,
            "the plan's metrics are its slots'"
        );
        assert_eq!(run.history.len(), 3, "the initial point and both iterations, the second up to the failure");
        assert_eq!(run.history[2].blocks.len(), 1, "the power block ran before the failure");
        let record = run.record();
        assert_eq!(record.maee, Some(kept.maee), "the start's record has its plan");
        assert!(record.error.as_deref().is_some_and(|e| e.contains("InsufficientProgress")), "and the reason it ended");
        assert_eq!(best(&[run]), Some(0), "it competes for the plan");
    }

    /// The race after one iteration: a start 200× behind the leader is stopped though it
    /// climbed 100× (a city's circles against its window tours), one at 21 % that climbed
    /// 2.8× runs on (paper_eps003's CD start 1, which won), and the leader runs on.
    #[test]
    fn the_race_stops_a_hopeless_start_however_fast_it_climbs() {
        let (_, solver, run) = flaky_start(usize::MAX);
        let at = |mut run: Run, index: usize, before: f64, now: f64| {
            run.index = index;
            run.history.push(run.history[0].clone());
            run.history[0].maee = before;
            run.history[1].maee = now;
            run.current.as_mut().expect("a plan").maee = now;
            run
        };
        let clone = |r: &Run| Run {
            blocks: Vec::new(),
            slots: r.slots.clone(),
            current: r.current,
            history: r.history.clone(),
            label: r.label.clone(),
            error: None,
            ..*r
        };
        let mut runs =
            vec![at(clone(&run), 0, 1e5, 1e6), at(clone(&run), 1, 50.0, 5e3), at(clone(&run), 2, 0.075e6, 0.21e6)];
        race(&mut runs, &solver, 1, &|_| ());
        let raced: Vec<Option<usize>> = runs.iter().map(|r| r.raced_out).collect();
        assert_eq!(raced, vec![None, Some(1), None]);
    }

    /// The first iteration's second wave: a start 1000× below the best initial point (a city's
    /// circles against its window tours) is stopped before its first iteration once the
    /// leader has had its own; where the leader fails in that iteration, the start runs.
    #[test]
    fn the_first_iteration_stops_a_hopeless_start_after_the_leader_iterated() {
        for leader_fails in [false, true] {
            let (scene, solver, leader) = flaky_start(if leader_fails { 1 } else { usize::MAX });
            let (_, _, mut low) = flaky_start(usize::MAX);
            low.index = 1;
            let maee = leader.current.as_ref().expect("a plan").maee / 1000.0;
            low.current.as_mut().expect("a plan").maee = maee;
            low.history[0].maee = maee;
            let mut runs = vec![leader, low];
            first_iteration(&mut runs, &scene, &solver, &|_| ());
            assert_eq!(runs[0].current.is_none(), leader_fails);
            let low = &runs[1];
            if leader_fails {
                assert_eq!((low.raced_out, low.history.len()), (None, 2), "the start runs its first iteration");
            } else {
                assert_eq!((low.raced_out, low.history.len()), (Some(0), 1), "the start is stopped before it");
            }
        }
    }

    /// A failure in the first iteration still fails the start: the blocks cannot run here.
    #[test]
    fn a_block_that_fails_in_the_first_iteration_fails_its_start() {
        let (scene, solver, mut run) = flaky_start(1);
        run.iterate(&scene, &solver, 1, &|_| ());
        assert!(run.done && run.error.is_some() && run.current.is_none());
        assert_eq!(run.record().maee, None);
        assert_eq!(best(&[run]), None);
    }
}
