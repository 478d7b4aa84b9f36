//! The one penalty loop for relaxed binaries and ranks: scheduling's (P1.1) and Appendix A's
//! (P̃3.1) penalise Σ(α − α²) on the relaxed α, Algorithm 1 the rank gap of W; each grows its
//! weight μ from step to step while the relaxation is not yet binary (or rank one).

use crate::plan::Termination;

/// The penalty weight's schedule: 0 or `start` first, then ×`growth` per relaxed step, at most
/// `max`.
#[derive(Debug, Clone, Copy)]
pub struct Penalty {
    pub mu: f64,
    pub start: f64,
    pub growth: f64,
    pub max: f64,
}

impl Penalty {
    /// μ = 0 on the first step (the plain relaxation), then `start`, ×`growth`, unbounded.
    pub fn from_zero(start: f64, growth: f64) -> Penalty {
        Penalty { mu: 0.0, start, growth, max: f64::INFINITY }
    }

    /// μ = `start` on the first step, then ×`growth` up to `max`.
    pub fn from_start(start: f64, growth: f64, max: f64) -> Penalty {
        Penalty { mu: start, start, growth, max }
    }

    fn grow(&mut self) {
        self.mu = if self.mu == 0.0 { self.start } else { (self.mu * self.growth).min(self.max) };
    }
}

/// What one penalised step found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Still fractional (or of higher rank): the weight grows for the next step.
    Relaxed,
    /// Binary: the next step keeps the weight.
    Binary,
    /// Done, for this reason.
    Stop(Termination),
}

/// Runs `step(index, μ)` at most `max_steps` times with the weight growing after every
/// [`Flow::Relaxed`] step; returns why it stopped ([`Termination::IterationCap`] when the steps
/// ran out). An error from a step ends the loop and is returned.
pub fn run<E>(
    mut penalty: Penalty,
    max_steps: usize,
    mut step: impl FnMut(usize, f64) -> Result<Flow, E>,
) -> Result<Termination, E> {
    for index in 0..max_steps {
        match step(index, penalty.mu)? {
            Flow::Relaxed => penalty.grow(),
            Flow::Binary => {}
            Flow::Stop(t) => return Ok(t),
        }
    }
    Ok(Termination::IterationCap)
}
