//! Why planning failed.

use crate::plan::BlockKind;

/// Why planning failed.
#[derive(Debug, Clone, thiserror::Error)]
pub enum PlanError {
    /// Fewer slots than UEs: some UE gets none, so mAEE is 0 whatever the plan.
    #[error("{slots} slots cannot serve {ues} UEs: mAEE is 0 whatever the plan (lengthen mission.duration_s or shorten mission.slot_s)")]
    TooFewSlots { slots: usize, ues: usize },
    /// No UE can be served covertly at any power in some slot of the initial point.
    #[error("covertness cannot be met: {0}")]
    Infeasible(String),
    /// A block that could not produce a point; `slot` where one slot is to blame.
    #[error("{block} block{}: {problem}", slot.map_or(String::new(), |s| format!(", slot {s}")))]
    Block { block: BlockKind, slot: Option<usize>, problem: String },
    /// An initial point that breaks a flight constraint (a lap or a tour that cannot be flown).
    #[error("no initial point: {0}")]
    Start(String),
    /// Bob's link is too weak to carry any rate: nothing to optimise.
    #[error("the link budget leaves nothing to plan: {0}")]
    LinkBudget(String),
    /// Every start failed; the first start's reason.
    #[error("all {count} starts failed; the first: {first}")]
    AllStarts { count: usize, first: Box<PlanError> },
}
