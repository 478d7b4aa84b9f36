//! Why planning failed, as data: the recorder of a sweep row, a test or a caller reads the
//! variant; the message is for the user.

use crate::conic::ConicError;
use crate::plan::BlockKind;
use crate::scene::Craft;

/// What stopped a block.
#[derive(Debug, Clone, thiserror::Error)]
pub enum BlockProblem {
    /// The conic solver could not solve the block's program (boxed: it carries the solve's
    /// statistics, and errors travel in every block's `Result`).
    #[error("{0}")]
    Conic(Box<ConicError>),
    /// The block's data admit no program (degenerate gains, no covert UE).
    #[error("{0}")]
    Data(String),
    /// This build lacks what the block needs.
    #[error("{0}")]
    Unavailable(&'static str),
}

impl From<ConicError> for BlockProblem {
    fn from(e: ConicError) -> BlockProblem {
        BlockProblem::Conic(Box::new(e))
    }
}

/// Why planning failed.
#[derive(Debug, Clone, thiserror::Error)]
pub enum PlanError {
    /// Fewer slots than UEs: some UE gets none, so mAEE is 0 whatever the plan.
    #[error("{slots} slots cannot serve {ues} UEs: mAEE is 0 whatever the plan (lengthen mission.duration_s or shorten mission.slot_s)")]
    TooFewSlots { slots: usize, ues: usize },
    /// More (slot, UE) pairs than the planner plans in bounded time: each block's programs
    /// grow with them (the scheduling program has a variable per pair).
    #[error("{ues} UEs over {slots} slots are {} (slot, UE) pairs, more than the {} the planner plans in minutes on 2 cores (every block grows with them; the scheduling program has a variable per pair): plan fewer UEs, a shorter mission (mission.duration_s) or longer slots (mission.slot_s), or `--scheme iftr` for the initial point alone", slots * ues, limit)]
    TooLarge { slots: usize, ues: usize, limit: usize },
    /// The initial point cannot give UE `ue` its `quota` slots covertly.
    #[error("covertness cannot be met: UE {ue} cannot be given {quota} slots of the initial point")]
    Starved { ue: usize, quota: usize },
    /// No positive AP power serves `ue` covertly in `slot` from the initial trajectories.
    #[error("covertness cannot be met: slot {slot}: UE {ue} cannot be served covertly at any positive AP power from the initial trajectories")]
    Uncovert { slot: usize, ue: usize },
    /// A block that could not produce a point; `slot` where one slot is to blame.
    #[error("{block} block{}: {problem}", slot.map_or(String::new(), |s| format!(", slot {s}")))]
    Block { block: BlockKind, slot: Option<usize>, problem: BlockProblem },
    /// Start `start`'s initial point breaks the constraint `constraint` (as the verifier names
    /// it) in `slot`, by `relative`.
    #[error("no initial point: {start} breaks `{constraint}` (slot {}, {relative:.3e} relative)", slot.map_or("-".into(), |s| s.to_string()))]
    StartBreaks { start: String, constraint: &'static str, slot: Option<usize>, relative: f64 },
    /// A tour's tracking program for `craft` that the conic solver could not solve.
    #[error("no initial point: {tour}: the {} tracking program failed: {problem}", craft.name())]
    TourTracking { tour: String, craft: Craft, problem: String },
    /// No start at all (a scheme with no initial point).
    #[error("no initial point: no start")]
    NoStart,
    /// UE `ue` is reached from no position of the zone at the UIRS altitude: `buildings`
    /// (indices into the scene's) block AP→UIRS or UIRS→UE everywhere.
    #[error("the link budget leaves nothing to plan: UE {ue} can be reached from no position of the zone at the UIRS altitude ({altitude_m} m): {} block AP→UIRS or UIRS→UE {ue} everywhere", buildings.iter().map(|b| format!("buildings[{b}]")).collect::<Vec<_>>().join(", "))]
    Unreachable { ue: usize, altitude_m: f64, buildings: Vec<usize> },
    /// Bob's link is too weak to carry any rate: UE `ue`'s best SNR over the zone.
    #[error("the link budget leaves nothing to plan: UE {ue}'s best SNR is {snr_db:.1} dB (p_a_max_w = {p_a_max_w} W, L = {elements}, radio.noise_dbm = {noise_dbm} dBm, the zone at the UIRS altitude): raise the power or the IRS, or lower the noise")]
    WeakLink { ue: usize, snr_db: f64, p_a_max_w: f64, elements: usize, noise_dbm: f64 },
    /// A failure with what the user can do about it (a budget too small for the program's
    /// scale, [`crate::planner::covert_cap::budget_hint`]).
    #[error("{error}{hint}")]
    Hinted { error: Box<PlanError>, hint: String },
    /// Every start failed; the first start's reason.
    #[error("all {count} starts failed; the first: {first}")]
    AllStarts { count: usize, first: Box<PlanError> },
}

impl PlanError {
    /// The error with its building indices taken from a list of some of the scene's
    /// buildings (`kept[i]` is the scene's index of the list's building i) back to the scene's.
    pub fn renumbered(self, kept: &[usize]) -> PlanError {
        match self {
            PlanError::Unreachable { ue, altitude_m, buildings } => PlanError::Unreachable {
                ue,
                altitude_m,
                buildings: buildings.into_iter().map(|b| kept.get(b).copied().unwrap_or(b)).collect(),
            },
            PlanError::AllStarts { count, first } => {
                PlanError::AllStarts { count, first: Box::new(first.renumbered(kept)) }
            }
            PlanError::Hinted { error, hint } => PlanError::Hinted { error: Box::new(error.renumbered(kept)), hint },
            other => other,
        }
    }

    /// The reason in the user's terms, for a progress line or a failed command's last line:
    /// what could not be done and what to change, without the conic solver's status (the
    /// plan's history of the start, and `--verbose`, keep the whole message).
    pub fn plain(&self) -> String {
        // (The final line of a failed command is said in these terms too; `--verbose` gives
        // the whole message.)
        match self {
            PlanError::Block { block, slot, .. } => format!(
                "the {block} block found no usable solution{}",
                slot.map_or(String::new(), |s| format!(" in slot {s}"))
            ),
            PlanError::TourTracking { tour, craft, .. } => {
                format!("no initial point: the {} cannot fly the {tour} within its limits", craft.name().to_uppercase())
            }
            PlanError::AllStarts { count, first } => format!("all {count} starts failed; the first: {}", first.plain()),
            PlanError::Hinted { error, hint } => format!("{}{hint}", error.plain()),
            other => other.to_string(),
        }
    }
}
