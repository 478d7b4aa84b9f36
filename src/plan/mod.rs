//! The planning stage: the paper's BSCA (Algorithm 4) over user scheduling (P1), power (P2),
//! IRS phases (P3, closed form), the UCJ trajectory (P4) and the UIRS trajectory (P5).
//!
//! Each block is one step that proposes a new [`Plan`]; the loop in [`bsca`] owns acceptance
//! (a block is kept only if the true mAEE does not decrease), the stopping rule and the
//! history, and reports to [`Observer`]s.

pub mod beam;
pub mod bsca;
pub mod conic;
pub mod init;
pub mod power;
pub mod schedule;
pub mod trajectory;
pub mod verify;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::links::SlotGains;
use crate::scene::{Craft, Scene};

pub use bsca::{plan, Block, Event, Observer};

/// Which blocks the planner runs (Section V's schemes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Scheme {
    /// Joint trajectory and communication design: every block.
    Jtcd,
    /// Communication design only: scheduling and powers on the initial trajectories.
    Cd,
    /// Trajectory design only: both trajectories with the initial scheduling and powers.
    Td,
    /// The initial feasible point.
    Iftr,
}

impl Scheme {
    pub fn blocks(self) -> &'static [Block] {
        match self {
            Scheme::Jtcd => &[Block::Schedule, Block::Power, Block::Ucj, Block::Uirs],
            Scheme::Cd => &[Block::Schedule, Block::Power],
            Scheme::Td => &[Block::Ucj, Block::Uirs],
            Scheme::Iftr => &[],
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Scheme::Jtcd => "jtcd",
            Scheme::Cd => "cd",
            Scheme::Td => "td",
            Scheme::Iftr => "iftr",
        }
    }
}

/// One slot of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Slot {
    /// The scheduled UE (Bob), an index into the scene's UEs.
    pub ue: usize,
    /// AP transmit power p_a, W.
    pub p_a: f64,
    /// UCJ peak jamming power p̂_j, W.
    pub p_j_hat: f64,
    /// UIRS position and velocity (m, m/s).
    pub q_r: [f64; 3],
    pub v_r: [f64; 3],
    /// UCJ position and velocity.
    pub q_j: [f64; 3],
    pub v_j: [f64; 3],
    /// IRS phases φ_l in [0, 2π), unit amplitude, in the order l = (l_x−1)L_y + l_y.
    pub irs_phases: Vec<f64>,
}

impl Slot {
    pub fn q_r(&self) -> Vector3<f64> {
        Vector3::from(self.q_r)
    }
    pub fn q_j(&self) -> Vector3<f64> {
        Vector3::from(self.q_j)
    }
    pub fn v_r(&self) -> Vector3<f64> {
        Vector3::from(self.v_r)
    }
    pub fn v_j(&self) -> Vector3<f64> {
        Vector3::from(self.v_j)
    }
    pub fn position(&self, craft: Craft) -> Vector3<f64> {
        match craft {
            Craft::Uirs => self.q_r(),
            Craft::Ucj => self.q_j(),
        }
    }
    pub fn velocity(&self, craft: Craft) -> Vector3<f64> {
        match craft {
            Craft::Uirs => self.v_r(),
            Craft::Ucj => self.v_j(),
        }
    }
    pub fn set_state(&mut self, craft: Craft, q: Vector3<f64>, v: Vector3<f64>) {
        let (qs, vs) = match craft {
            Craft::Uirs => (&mut self.q_r, &mut self.v_r),
            Craft::Ucj => (&mut self.q_j, &mut self.v_j),
        };
        *qs = q.into();
        *vs = v.into();
    }
}

/// The figures of merit of Section V, from the true formulas.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// min_k (1/N) Σ_n α_k[n] R^lb_k[n] / (P_r[n] + P_j[n]), bits/J.
    pub maee: f64,
    /// min_k (1/N) Σ_n α_k[n] R^lb_k[n], bits/s.
    pub mact_bps: f64,
    /// (1/N) Σ_n (P_r[n] + P_j[n]), W: both UAVs' average propulsion power.
    pub apc_w: f64,
    /// The UE that attains the minimum.
    pub worst_ue: usize,
}

/// Wall time of each block in one outer iteration, and clarabel's share of it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BlockTimes {
    pub schedule_s: f64,
    pub power_s: f64,
    pub ucj_s: f64,
    pub uirs_s: f64,
    /// clarabel's own solve time, summed over the iteration's conic programs.
    pub solver_s: f64,
    pub conic_solves: usize,
    /// SCA steps taken by the trajectory blocks (kept and rejected).
    pub ucj_steps: usize,
    pub uirs_steps: usize,
}

/// One outer BSCA iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Iteration {
    /// 0 is the initial point.
    pub iteration: usize,
    pub maee: f64,
    pub mact_bps: f64,
    pub apc_w: f64,
    /// Blocks whose proposal was kept in this iteration.
    pub accepted: Vec<Block>,
    pub times: BlockTimes,
    /// Planned trajectories after this iteration (for the recording's `bsca_iteration`).
    pub q_r: Vec<[f64; 3]>,
    pub q_j: Vec<[f64; 3]>,
}

/// An optimised schedule: what the twin flies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub scene: String,
    pub scheme: Scheme,
    pub epsilon: f64,
    pub slot_s: f64,
    pub slots: Vec<Slot>,
    pub history: Vec<Iteration>,
    pub metrics: Metrics,
    pub wall_s: f64,
}

impl Plan {
    /// The true metrics of the plan's slots.
    pub fn evaluate(&self, scene: &Scene) -> Metrics {
        metrics(scene, &self.slots)
    }
}

/// Bob's rate lower bound R^lb in one slot, with the slot's own IRS phases.
/// A slot that names no valid UE carries no rate (the verifier reports it).
pub fn slot_rate(scene: &Scene, slot: &Slot) -> f64 {
    if slot.ue >= scene.ues.len() {
        return 0.0;
    }
    let gains = SlotGains::with_phases(scene, &slot.q_r(), &slot.q_j(), &slot.irs_phases);
    gains.bob(scene, slot.ue, slot.p_a, slot.p_j_hat).rate_lower_bound(scene.radio.bandwidth_hz)
}

/// Both UAVs' propulsion power in one slot.
pub fn slot_power(scene: &Scene, slot: &Slot) -> f64 {
    scene.uirs.propulsion.power(slot.v_r().norm()) + scene.ucj.propulsion.power(slot.v_j().norm())
}

/// mAEE, mACT and APC of a list of slots, from the true formulas.
pub fn metrics(scene: &Scene, slots: &[Slot]) -> Metrics {
    Metrics::of_slots(scene.ues.len(), slots.iter().map(|s| (s.ue, slot_rate(scene, s), slot_power(scene, s))))
}

impl Metrics {
    /// mAEE, mACT and APC of `ues` UEs from each slot's (Bob, rate in bit/s, both UAVs'
    /// propulsion power in W); the planner's and the twin's figures both come from here.
    pub fn of_slots(ues: usize, slots: impl ExactSizeIterator<Item = (usize, f64, f64)>) -> Metrics {
        let n = slots.len().max(1) as f64;
        let mut aee = vec![0.0; ues];
        let mut act = vec![0.0; ues];
        let mut power = 0.0;
        for (ue, rate, p) in slots {
            if ue < ues {
                aee[ue] += rate / p / n;
                act[ue] += rate / n;
            }
            power += p / n;
        }
        let (worst_ue, maee) = aee.iter().copied().enumerate().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap_or((0, 0.0));
        let mact_bps = act.iter().copied().fold(f64::INFINITY, f64::min);
        Metrics { maee, mact_bps: if mact_bps.is_finite() { mact_bps } else { 0.0 }, apc_w: power, worst_ue }
    }
}

/// A proposal is kept only if the verifier's checks hold to this (relative; the verifier's own
/// pass mark is 10⁻⁶, so kept plans pass it with room).
pub const STEP_TOLERANCE: f64 = 1e-7;

/// Where the planner puts p_a at its covert cap, it stays this fraction below: the trajectory
/// blocks tighten their linearised covertness by less (their `MARGIN`), so the point they
/// start from is strictly inside and their conic programs keep an interior.
pub const COVERT_SLACK: f64 = 1e-4;

/// p_a at the covert cap `cap`·p̂_j, less the slack.
pub fn capped_p_a(cap: f64, p_j_hat: f64) -> f64 {
    cap * p_j_hat * (1.0 - COVERT_SLACK)
}

/// What a block's conic solves cost, for the history.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    pub solver_s: f64,
    pub solves: usize,
    /// The SCA steps of a trajectory block (Algorithms 2 and 3).
    pub steps: Vec<InnerStep>,
}

/// One SCA step of a trajectory block.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InnerStep {
    /// Trust region of the step, m.
    pub trust_m: f64,
    /// The true mAEE after the step, if it was kept.
    pub maee: Option<f64>,
    pub accepted: bool,
}

/// Why planning failed.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// No UE can be served covertly at any power in some slot of the initial point.
    #[error("covertness cannot be met: {0}")]
    Infeasible(String),
    /// A block that could not produce a point; `slot` where one slot is to blame.
    #[error("{block} block{}: {problem}", slot.map_or(String::new(), |s| format!(", slot {s}")))]
    Block { block: Block, slot: Option<usize>, problem: String },
}
