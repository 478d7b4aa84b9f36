//! The one acceptance rule and the one SCA loop of the planner.
//!
//! Every block's proposal, and every inner SCA step, is kept only if the true formulas say it
//! is feasible and the true mAEE did not drop ([`accept`]). The trajectory blocks (Algorithms 2
//! and 3, and the joint blocks) and the paper's power SCA (P2.2) all run [`run`]: one convex
//! step at the local point, the acceptance rule, a trust region that grows on a kept step and
//! shrinks on a rejected one, and a recorded reason for stopping.

use super::error::PlanError;
use crate::conic::{ConicError, SolveStats};
use crate::plan::{metrics, BeamSlot, BlockKind, InnerStep, Metrics, Slot, Termination};
use crate::scene::Scene;
use crate::settings::{SolverSettings, TrustSettings};
use crate::verify;

/// A step that could not propose a point, and what its failed solve cost.
#[derive(Debug, Clone)]
pub struct Failed {
    pub error: PlanError,
    pub stats: SolveStats,
}

impl Failed {
    /// A failed conic solve of `block`.
    pub fn solve(block: BlockKind, e: ConicError) -> Failed {
        Failed { stats: e.stats(), error: PlanError::Block { block, slot: None, problem: e.into() } }
    }
}

impl std::fmt::Display for Failed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.error.fmt(f)
    }
}

/// A proposal is kept only if the verifier's checks hold to this (relative; the verifier's own
/// pass mark is 10⁻⁶, so kept plans pass it with room).
pub const STEP_TOLERANCE: f64 = 1e-7;

/// What a block's solves cost and how it ended, for the history.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub solver_s: f64,
    pub solves: usize,
    pub ipm_iterations: u64,
    /// Solves that reached only clarabel's reduced accuracy (every such point is still
    /// checked with the true formulas before it is kept).
    pub inexact: usize,
    /// The SCA steps of an iterative block.
    pub steps: Vec<InnerStep>,
    pub termination: Termination,
    /// The beam block's per-slot report (empty for the other blocks).
    pub beam: Vec<BeamSlot>,
}

impl Default for Outcome {
    fn default() -> Outcome {
        Outcome {
            solver_s: 0.0,
            solves: 0,
            ipm_iterations: 0,
            inexact: 0,
            steps: Vec::new(),
            termination: Termination::Converged,
            beam: Vec::new(),
        }
    }
}

impl Outcome {
    /// Adds another outcome's solves (a block made of sub-blocks).
    pub fn absorb(&mut self, other: &Outcome) {
        self.solver_s += other.solver_s;
        self.solves += other.solves;
        self.ipm_iterations += other.ipm_iterations;
        self.inexact += other.inexact;
        self.steps.extend(other.steps.iter().copied());
    }

    /// Counts one conic solve.
    pub fn count(&mut self, stats: &SolveStats) {
        self.solves += 1;
        self.solver_s += stats.solver_s;
        self.ipm_iterations += stats.iterations as u64;
        self.inexact += stats.almost as usize;
    }
}

/// The acceptance rule: the true metrics of `proposal` if every constraint holds to
/// [`STEP_TOLERANCE`] and its true mAEE is at least `value`.
pub fn accept(scene: &Scene, solver: &SolverSettings, value: f64, proposal: &[Slot]) -> Option<Metrics> {
    if verify::check_slots(scene, solver, proposal).worst_relative() > STEP_TOLERANCE {
        return None;
    }
    let m = metrics(scene, solver.objective_over, proposal);
    (m.maee >= value).then_some(m)
}

/// Relative gain from `before` to `after`.
pub fn relative_gain(before: f64, after: f64) -> f64 {
    (after - before) / before.abs().max(f64::MIN_POSITIVE)
}

/// A trust region: its first, largest and smallest size and the factors on a kept and a
/// rejected step.
#[derive(Debug, Clone, Copy)]
pub struct TrustRegion {
    pub initial: f64,
    pub max: f64,
    pub min: f64,
    pub grow: f64,
    pub shrink: f64,
}

impl TrustRegion {
    pub fn of(t: &TrustSettings) -> TrustRegion {
        TrustRegion { initial: t.initial_m, max: t.max_m, min: t.min_m, grow: t.grow, shrink: t.shrink }
    }
}

/// How an SCA loop runs.
#[derive(Debug, Clone, Copy)]
pub struct Loop {
    /// Without one, the first rejected step ends the loop.
    pub trust: Option<TrustRegion>,
    /// Stop when a kept step gains less than this fraction.
    pub tolerance: f64,
    pub max_steps: usize,
}

/// SCA from `start`: `step(local point, trust)` proposes the next point from one convex
/// program; kept points never lower the true mAEE. Returns the last kept point.
pub fn run(
    scene: &Scene,
    solver: &SolverSettings,
    start: &[Slot],
    how: Loop,
    mut step: impl FnMut(&[Slot], f64) -> Result<(Vec<Slot>, SolveStats), Failed>,
) -> (Vec<Slot>, Outcome) {
    let mut current = start.to_vec();
    let mut value = metrics(scene, solver.objective_over, &current).maee;
    let mut trust = how.trust.map_or(0.0, |t| t.initial);
    let mut outcome = Outcome { termination: Termination::IterationCap, ..Outcome::default() };
    for _ in 0..how.max_steps {
        let (kept, failed) = match step(&current, trust) {
            Ok((candidate, stats)) => {
                outcome.count(&stats);
                (accept(scene, solver, value, &candidate).map(|m| (candidate, m.maee)), false)
            }
            Err(failed) => {
                // A failed solve costs what it cost.
                outcome.count(&failed.stats);
                (None, true)
            }
        };
        outcome.steps.push(InnerStep { trust_m: trust, maee: kept.as_ref().map(|k| k.1), accepted: kept.is_some() });
        match (kept, how.trust) {
            (Some((candidate, v)), t) => {
                let gain = relative_gain(value, v);
                current = candidate;
                value = v;
                if let Some(t) = t {
                    trust = (trust * t.grow).min(t.max);
                }
                if gain <= how.tolerance {
                    outcome.termination = Termination::Converged;
                    break;
                }
            }
            (None, Some(t)) => {
                trust *= t.shrink;
                if trust < t.min {
                    outcome.termination = if failed { Termination::SolverFailure } else { Termination::TrustCollapsed };
                    break;
                }
            }
            (None, None) => {
                outcome.termination = if failed { Termination::SolverFailure } else { Termination::NoProgress };
                break;
            }
        }
    }
    (current, outcome)
}
