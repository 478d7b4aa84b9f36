//! A plan's history: the outer BSCA iterations of the winning start, each block's run in them,
//! and every start's result (what the recording's `bsca_iteration` timeline and the progress
//! display show).

use serde::{Deserialize, Deserializer, Serialize};

use crate::scene::Craft;

/// A block of variables (Section III's sub-problems), as a plan's history names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BlockKind {
    Schedule,
    Power,
    Ucj,
    Uirs,
    /// Scheduling and power together, Appendix A's (P̃3.1) (`schedule_power = "joint"`).
    #[serde(rename = "schedule_power")]
    SchedulePower,
    /// The IRS phases by Algorithm 1 (`beam = "sdr"`), then the powers for them.
    Beam,
    /// Among buildings, JTCD's move that is not local: both UAVs to a window of the worst UE
    /// and back ([`crate::planner::moves`]).
    Detour,
}

impl BlockKind {
    /// The trajectory block of a UAV.
    pub fn trajectory(craft: Craft) -> BlockKind {
        match craft {
            Craft::Uirs => BlockKind::Uirs,
            Craft::Ucj => BlockKind::Ucj,
        }
    }
}

impl std::fmt::Display for BlockKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            BlockKind::Schedule => "scheduling (P1)",
            BlockKind::Power => "power (P2)",
            BlockKind::Ucj => "UCJ trajectory (P4)",
            BlockKind::Uirs => "UIRS trajectory (P5)",
            BlockKind::SchedulePower => "scheduling and power (P̃3.1, Appendix A)",
            BlockKind::Beam => "IRS beamforming (P3, SDR)",
            BlockKind::Detour => "detour to a window",
        })
    }
}

/// Why a block stopped (as argmin's `TerminationReason`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// The relative gain of a kept step fell to the block's tolerance (or a one-solve block
    /// solved).
    Converged,
    /// The step cap was reached.
    IterationCap,
    /// Rejected steps shrank the trust region below its floor.
    TrustCollapsed,
    /// A step without a trust region was rejected: nothing smaller to try.
    NoProgress,
    /// The conic solver failed on a step (counted as a rejection where a trust region can
    /// shrink).
    SolverFailure,
}

/// One SCA step of an iterative block.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InnerStep {
    /// Trust region of the step, m (0 for a block without one).
    pub trust_m: f64,
    /// The true mAEE after the step, if it was kept.
    pub maee: Option<f64>,
    pub accepted: bool,
}

/// How a slot's phases were obtained by the beam block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Extraction {
    /// The top eigenvector of a rank-one solution (gap below the tolerance).
    Eigenvector,
    /// The best Gaussian randomisation: the rank penalty did not close the gap.
    Randomisation,
    /// The aligned phases: no candidate of the relaxation did better on the slot's objective.
    Aligned,
}

/// One slot's outcome of the beam block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BeamSlot {
    pub slot: usize,
    /// λ_{L−1}/λ_L of the last relaxed solution (0 for an exactly rank-one W); None where
    /// the relaxation could not be solved (the slot kept the aligned phases).
    pub gap: Option<f64>,
    /// Rank-penalty steps after the first relaxation.
    pub steps: usize,
    pub extraction: Extraction,
    /// Bob's array gain |e_kᴴΦe_a|² with the chosen phases, and the relaxation's value of it.
    pub bob_gain: f64,
    pub sdr_bob_gain: Option<f64>,
    /// The first relaxation's value of the slot's objective: an upper bound on it.
    pub sdr_objective: Option<f64>,
    /// The slot's objective (Bob's gain, or with the exact leakage its ratio to the largest
    /// weighted leakage) for the chosen phases and for the aligned ones.
    pub objective: f64,
    pub aligned_objective: f64,
}

/// One block's run in an outer iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlockRun {
    pub block: BlockKind,
    /// Whether its proposal was kept.
    pub accepted: bool,
    pub termination: Termination,
    pub wall_s: f64,
    /// clarabel's own solve time, summed over the block's conic programs.
    pub solver_s: f64,
    pub conic_solves: usize,
    pub ipm_iterations: u64,
    /// Solves that reached only clarabel's reduced accuracy.
    pub inexact_solves: usize,
    /// SCA steps taken (kept and rejected); 0 for one-solve blocks.
    pub sca_steps: usize,
    /// The true mAEE after the block (the previous one where it was rejected).
    pub maee: f64,
    /// The beam block's per-slot gaps and extractions.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub beam: Vec<BeamSlot>,
}

/// One outer BSCA iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Iteration {
    /// 0 is the initial point.
    pub iteration: usize,
    pub maee: f64,
    pub mact_bps: f64,
    pub apc_w: f64,
    pub blocks: Vec<BlockRun>,
    /// Planned trajectories after this iteration (for the recording's `bsca_iteration`).
    pub q_r: Vec<[f64; 3]>,
    pub q_j: Vec<[f64; 3]>,
}

impl Iteration {
    pub fn solver_s(&self) -> f64 {
        self.blocks.iter().map(|b| b.solver_s).sum()
    }
    pub fn conic_solves(&self) -> usize {
        self.blocks.iter().map(|b| b.conic_solves).sum()
    }
    pub fn ipm_iterations(&self) -> u64 {
        self.blocks.iter().map(|b| b.ipm_iterations).sum()
    }
    /// SCA steps of one block in this iteration.
    pub fn sca_steps(&self, block: BlockKind) -> usize {
        self.blocks.iter().filter(|b| b.block == block).map(|b| b.sca_steps).sum()
    }
}

/// A coarser grid a plan went through (coarse to fine, `solver.coarse_slots`): the plan on
/// it, which the next grid started from, lifted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoarseLevel {
    pub slots: usize,
    /// The start that won on this grid, its outer iterations, and the plan's mAEE.
    pub start: String,
    pub outer_iterations: usize,
    pub maee: f64,
    pub wall_s: f64,
    /// Why the next grid did not start from this grid's plan (none was made, or it could not
    /// start there): the next grid, or where none was made the mission's, was planned from its
    /// own starts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift_error: Option<String>,
}

/// One initial point the planner started from, and where it ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartRun {
    pub index: usize,
    /// What the start is: `circles`, or a tour of the UEs' best positions.
    pub label: String,
    /// mAEE of the initial point and of the start's final plan (None where it failed before
    /// its first plan or in its first iteration). With `error` too, the start ended on a
    /// block's failure in a later iteration and kept the plan it had.
    pub initial_maee: Option<f64>,
    pub maee: Option<f64>,
    pub error: Option<String>,
    pub outer_iterations: usize,
    /// The outer iteration after which the race stopped this start (None: it ran to its end).
    #[serde(default)]
    pub raced_out: Option<usize>,
    pub wall_s: f64,
    pub solver_s: f64,
    pub conic_solves: usize,
    pub ipm_iterations: u64,
}

/// A plan's history or starts as far as this build reads them: a list of another release's
/// shape is left out (empty), since the plan's slots, not its history, are what is judged.
pub fn lenient<'de, D: Deserializer<'de>, T: serde::de::DeserializeOwned>(d: D) -> Result<Vec<T>, D::Error> {
    let value = serde_json::Value::deserialize(d)?;
    Ok(serde_json::from_value(value).unwrap_or_default())
}
