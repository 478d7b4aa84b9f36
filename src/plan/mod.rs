//! The plan: what the planner produces and the verifier, the twin and the recording read. Plain
//! data that serialises, with its true figures of merit; nothing here knows how a plan is
//! optimised ([`crate::planner`] does).

pub mod history;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::links::{trapezoid, Judging, PathPoint, Piece, SlotAverage, SlotGains};
use crate::los;
use crate::scene::{Craft, Leg, Scene};
use crate::settings::{Beam, BlockForm, ObjectiveOver, SchedulePower, SolverSettings};

pub use history::{
    BeamSlot, BlockKind, BlockRun, CoarseLevel, Extraction, InnerStep, Iteration, StartRun, Termination,
};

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
    /// The blocks of one outer iteration, in order. With the paper's blocks, Algorithm 4's
    /// order (P1, P2, P4, P5). With the joint blocks from a tour, the trajectories come
    /// first: from a start whose schedule follows the geometry and whose powers leave
    /// covertness slack they move the UAVs and the powers together, where a power block run
    /// first would put p_a at the covert cap of the initial geometry and leave them a narrower
    /// climb. From the circles, whose schedule is IFTR's random draw (E13), scheduling comes
    /// first, so the UAVs follow a schedule worth following (the notebook's "What the joint
    /// blocks and the tour starts are worth" measures both orders).
    ///
    /// With `beam = "sdr"`, JTCD and CD end each iteration with the beam block: the blocks
    /// before it re-align the phases to their own proposals, so P3 goes last for its phases
    /// to stand.
    ///
    /// With `schedule_power = "joint"`, Appendix A's block takes the place of scheduling and
    /// power (which always run as a pair).
    pub fn blocks(self, solver: &SolverSettings, random_schedule: bool) -> Vec<BlockKind> {
        let base = self.base_blocks(solver.blocks, random_schedule).iter().copied();
        let mut blocks: Vec<BlockKind> = match solver.schedule_power {
            SchedulePower::Separate => base.collect(),
            SchedulePower::Joint => base
                .filter(|&b| b != BlockKind::Power)
                .map(|b| if b == BlockKind::Schedule { BlockKind::SchedulePower } else { b })
                .collect(),
        };
        if solver.beam == Beam::Sdr && matches!(self, Scheme::Jtcd | Scheme::Cd) {
            blocks.push(BlockKind::Beam);
        }
        blocks
    }

    fn base_blocks(self, form: BlockForm, random_schedule: bool) -> &'static [BlockKind] {
        match (self, form) {
            (Scheme::Jtcd, BlockForm::Paper) => {
                &[BlockKind::Schedule, BlockKind::Power, BlockKind::Ucj, BlockKind::Uirs]
            }
            (Scheme::Jtcd, BlockForm::Joint) if random_schedule => {
                &[BlockKind::Schedule, BlockKind::Power, BlockKind::Ucj, BlockKind::Uirs]
            }
            (Scheme::Jtcd, BlockForm::Joint) => {
                &[BlockKind::Ucj, BlockKind::Uirs, BlockKind::Schedule, BlockKind::Power]
            }
            (Scheme::Cd, _) => &[BlockKind::Schedule, BlockKind::Power],
            (Scheme::Td, _) => &[BlockKind::Ucj, BlockKind::Uirs],
            (Scheme::Iftr, _) => &[],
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

/// The format of plan.json this build writes. 1 has no `format` field; 2 adds it; 3 adds
/// `solver.covert_over` (a plan of 1 or 2 was made covert at its waypoints, and is read so);
/// 4 adds its value `"slot_mean"`, the default; 5 adds `solver.objective_over` (a plan of 1–4
/// counted Bob's rate at its waypoints, and is read so). This build reads all five, and a
/// plan whose history it cannot read is judged by its slots alone.
pub const PLAN_FORMAT: u32 = 5;

/// An optimised schedule: what the twin flies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// [`PLAN_FORMAT`] when written; 1 where the file has none.
    #[serde(default = "first_format")]
    pub format: u32,
    pub scene: String,
    /// `Scene::fingerprint` of the scene it was planned for, and that scene's plan inputs
    /// (so that a mismatch can name the fields that differ).
    #[serde(default)]
    pub scene_fingerprint: String,
    #[serde(default)]
    pub scene_inputs: std::collections::BTreeMap<String, serde_json::Value>,
    pub scheme: Scheme,
    pub epsilon: f64,
    pub slot_s: f64,
    pub slots: Vec<Slot>,
    /// The winning start's outer iterations; empty where the file has none, or one this
    /// build cannot read (a plan of an earlier release).
    #[serde(default, deserialize_with = "history::lenient")]
    pub history: Vec<Iteration>,
    pub metrics: Metrics,
    /// The settings it was planned with.
    pub solver: SolverSettings,
    /// The index of the start that won (best verified mAEE, ties to the lower index), and
    /// every start's result.
    #[serde(default)]
    pub start: usize,
    #[serde(default, deserialize_with = "history::lenient")]
    pub starts: Vec<StartRun>,
    /// The coarser grids it was planned on first, coarsest first (none: on its own grid
    /// only); `history` and `starts` are its own grid's.
    #[serde(default, skip_serializing_if = "Vec::is_empty", deserialize_with = "history::lenient")]
    pub coarse: Vec<CoarseLevel>,
    /// Wall time of the whole plan, every grid's.
    #[serde(default)]
    pub wall_s: f64,
}

fn first_format() -> u32 {
    1
}

/// Why a file is not a plan this build can judge.
#[derive(Debug, thiserror::Error)]
pub enum PlanFileError {
    #[error("not JSON: {0}")]
    Json(serde_json::Error),
    #[error(
        "plan format {found} is newer than this build reads (format {PLAN_FORMAT}): use the covert-twin that wrote it"
    )]
    Newer { found: u64 },
    #[error("not a plan of format {found} (this build writes format {PLAN_FORMAT}): {error}")]
    Shape { found: u64, error: serde_json::Error },
}

impl Plan {
    /// Its coarser grids for a summary line, coarsest first: "" where it had none, else
    /// ", first on 150 → 300 slots (55378.57 → 56012.40 bits/J)" and the like.
    pub fn coarse_text(&self) -> String {
        if self.coarse.is_empty() {
            return String::new();
        }
        let join = |f: &dyn Fn(&CoarseLevel) -> String| self.coarse.iter().map(f).collect::<Vec<_>>().join(" → ");
        let failed = self.coarse.iter().filter(|l| l.lift_error.is_some()).count();
        format!(
            ", first on {} slots ({} bits/J{})",
            join(&|l| l.slots.to_string()),
            join(&|l| format!("{:.2}", l.maee)),
            if failed > 0 { format!("; {failed} lifts failed, planned from their own starts") } else { String::new() }
        )
    }

    /// Reads a plan file's text: any format up to [`PLAN_FORMAT`] whose slots this build can
    /// judge, the history optional.
    pub fn from_json(text: &str) -> Result<Plan, PlanFileError> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(PlanFileError::Json)?;
        let found = value.get("format").and_then(serde_json::Value::as_u64).unwrap_or(1);
        if found > PLAN_FORMAT as u64 {
            return Err(PlanFileError::Newer { found });
        }
        let mut value = value;
        if let Some(solver) = value.get_mut("solver").and_then(serde_json::Value::as_object_mut) {
            // Before format 3 every plan was made covert at its waypoints only.
            if found < 3 {
                solver.entry("covert_over").or_insert_with(|| "waypoint".into());
            }
            // Before format 5 every plan counted Bob's rate at its waypoints.
            if found < 5 {
                solver.entry("objective_over").or_insert_with(|| "waypoint".into());
            }
        }
        serde_json::from_value(value).map_err(|error| PlanFileError::Shape { found, error })
    }

    /// The true metrics of the plan's slots.
    pub fn evaluate(&self, scene: &Scene) -> Metrics {
        metrics(scene, self.solver.objective_over, &self.slots)
    }
}

/// Bob's rate lower bound R^lb in one slot, with the slot's own IRS phases.
/// A slot that names no valid UE carries no rate (the verifier reports it).
pub fn slot_rate(scene: &Scene, slot: &Slot) -> f64 {
    if slot.ue >= scene.ues.len() {
        return 0.0;
    }
    let gains = SlotGains::with_phases(scene, &slot.q_r(), &slot.q_j(), &slot.irs_phases, Judging::NOMINAL);
    gains.bob(scene, slot.ue, slot.p_a, slot.p_j_hat).rate_lower_bound(scene.radio.bandwidth_hz)
}

/// Bob's rate in slot `n` of `slots` as the plan counts it (`solver.objective_over`):
/// - `SlotMean`: his mean R^lb over the slot's planned path ([`slot_path`], the scene's
///   `slot_samples` instants) with the slot's phases held, as the twin takes it over the flown
///   one: the beam's drift off him within the slot, and any part of it behind a shadow, cost
///   what they cost;
/// - `Waypoint`: [`slot_rate`] at the waypoint (the paper's model) where each of Bob's links
///   (AP→UIRS, UIRS→Bob, UCJ→Bob) is clear or blocked over the whole slot as at its waypoint,
///   which is always so without buildings; the slot's mean where a building blocks or frees
///   one for part of the slot.
pub fn slot_rate_on(scene: &Scene, objective_over: ObjectiveOver, slots: &[Slot], n: usize) -> f64 {
    let s = &slots[n];
    if s.ue >= scene.ues.len() || s.p_a <= 0.0 {
        return slot_rate(scene, s);
    }
    let path = || slot_path(scene.velocities_before(), slots, n, scene.slot_s, scene.simulation.slot_samples);
    if objective_over == ObjectiveOver::SlotMean {
        return crate::links::mean_bob_rate(scene, &s.irs_phases, s.ue, &path(), s.p_a, s.p_j_hat);
    }
    if scene.buildings.is_empty() {
        return slot_rate(scene, s);
    }
    let b = &scene.buildings;
    let q_k = &scene.ues[s.ue];
    let state = |q_r: &Vector3<f64>, q_j: &Vector3<f64>| {
        (
            los::blocker(b, &scene.ap, q_r).is_some() || los::blocker(b, q_r, q_k).is_some(),
            los::blocker(b, q_j, q_k).is_some(),
        )
    };
    let at_waypoint = state(&s.q_r(), &s.q_j());
    let path = path();
    if path.iter().all(|p| state(&p.q_r, &p.q_j) == at_waypoint) {
        return slot_rate(scene, s);
    }
    SlotAverage::over(scene, &s.irs_phases, s.ue, &path).mean_rate_lower_bound(scene, s.p_a, s.p_j_hat)
}

/// Both UAVs' planned positions over slot `n`, at `samples` equally spaced instants
/// τ ∈ [−δt/2, δt/2] about t_n with trapezoid weights: on the half-segments to the
/// neighbouring slots' midpoints, q[n] + v[n−1]τ before t_n and q[n] + v[n]τ after (where
/// the twin's reference runs; before slot 0 the UAVs fly at `before`, UIRS then UCJ:
/// [`Scene::velocities_before`], hovering before a mission).
pub fn slot_path(before: [Vector3<f64>; 2], slots: &[Slot], n: usize, slot_s: f64, samples: usize) -> Vec<PathPoint> {
    let s = &slots[n];
    let (v_r0, v_j0) = if n > 0 { (slots[n - 1].v_r(), slots[n - 1].v_j()) } else { (before[0], before[1]) };
    let taus: Vec<f64> = (0..samples).map(|i| slot_s * (i as f64 / (samples.max(2) - 1) as f64 - 0.5)).collect();
    let weights = trapezoid(&taus);
    taus.iter()
        .zip(weights)
        .map(|(&tau, weight)| {
            let (v_r, v_j) = if tau < 0.0 { (v_r0, v_j0) } else { (s.v_r(), s.v_j()) };
            PathPoint { weight, q_r: s.q_r() + v_r * tau, q_j: s.q_j() + v_j * tau }
        })
        .collect()
}

/// Pieces per half-segment of a slot's path in [`slot_pieces`]: the slot-mean bounds' second
/// order falls with the square of their length (8 pieces: 1/64 of the whole slot's).
pub const PIECES_PER_HALF: usize = 4;

/// Slot `n`'s planned path ([`slot_path`]) in [`PIECES_PER_HALF`] equal pieces per
/// half-segment, for the slot-mean bounds of covertness ([`crate::links::Worst::over_slot`]).
pub fn slot_pieces(before: [Vector3<f64>; 2], slots: &[Slot], n: usize, slot_s: f64) -> Vec<Piece> {
    let s = &slots[n];
    let (v_r0, v_j0) = if n > 0 { (slots[n - 1].v_r(), slots[n - 1].v_j()) } else { (before[0], before[1]) };
    let j = PIECES_PER_HALF;
    let piece_s = 0.5 * slot_s / j as f64;
    let mut pieces = Vec::with_capacity(2 * j);
    for (side, v_r, v_j) in [(-1.0, v_r0, v_j0), (1.0, s.v_r(), s.v_j())] {
        for i in 0..j {
            let tau = side * (i as f64 + 0.5) * piece_s;
            pieces.push(Piece {
                weight: 1.0 / (2 * j) as f64,
                q_r: s.q_r() + v_r * tau,
                q_j: s.q_j() + v_j * tau,
                half_r: 0.5 * v_r.norm() * piece_s,
                half_j: 0.5 * v_j.norm() * piece_s,
            });
        }
    }
    pieces
}

/// Slot `n`'s gains with `phases` as `judging` takes them: over the slot's mean, the worst
/// cases from its planned path ([`slot_pieces`]); the planner's and the verifier's one form.
pub fn slot_gains(scene: &Scene, slots: &[Slot], n: usize, phases: &[f64], judging: Judging) -> SlotGains {
    let s = &slots[n];
    let pieces = judging.spread.map(|_| slot_pieces(scene.velocities_before(), slots, n, scene.slot_s));
    SlotGains::judged(scene, &s.q_r(), &s.q_j(), phases, judging, pieces.as_deref())
}

/// Both UAVs' propulsion power at one slot's velocities v[n] (the paper's P_r[n] + P_j[n],
/// at the airspeeds in the design wind).
pub fn slot_power(scene: &Scene, slot: &Slot) -> f64 {
    scene.propulsion_power(Craft::Uirs, &slot.v_r()) + scene.propulsion_power(Craft::Ucj, &slot.v_j())
}

/// Both UAVs' hovering power: what they spend before the mission (holding still in the
/// design wind).
pub fn hover_power(scene: &Scene) -> f64 {
    Craft::BOTH.into_iter().map(|c| scene.propulsion_power(c, &Vector3::zeros())).sum()
}

/// Both UAVs' power before slot 0: hovering, or in a leg at the velocities flown into it.
pub fn power_before(scene: &Scene) -> f64 {
    Craft::BOTH.into_iter().map(|c| scene.propulsion_power(c, &scene.velocity_before(c))).sum()
}

/// Both UAVs' propulsion power in slot `n` of `slots` as the plan counts it: over the slot's
/// window [t_n − δt/2, t_n + δt/2] (`SlotMean`: half of it at v[n−1], [`power_before`] slot
/// 0, half at v[n]), or at v[n] (`Waypoint`, the paper's).
pub fn slot_power_on(scene: &Scene, objective_over: ObjectiveOver, slots: &[Slot], n: usize) -> f64 {
    let here = slot_power(scene, &slots[n]);
    match objective_over {
        ObjectiveOver::Waypoint => here,
        ObjectiveOver::SlotMean => {
            0.5 * (here + if n > 0 { slot_power(scene, &slots[n - 1]) } else { power_before(scene) })
        }
    }
}

/// mAEE, mACT and APC of a list of slots, from the true formulas, each slot counted over the
/// window `objective_over` says.
///
/// A leg's metrics are its whole mission's: the slots before it as the leg holds them, then
/// its own.
pub fn metrics(scene: &Scene, objective_over: ObjectiveOver, slots: &[Slot]) -> Metrics {
    let each = slot_figures(scene, objective_over, slots).into_iter();
    match &scene.leg {
        None => Metrics::of_slots(scene.ues.len(), each),
        Some(leg) => Metrics::after(leg, scene.ues.len(), each),
    }
}

/// Each slot's (Bob, rate in bit/s, both UAVs' power in W) as the plan counts them
/// (`objective_over`): what [`metrics`] sums.
pub fn slot_figures(scene: &Scene, objective_over: ObjectiveOver, slots: &[Slot]) -> Vec<(usize, f64, f64)> {
    (0..slots.len())
        .map(|n| {
            (slots[n].ue, slot_rate_on(scene, objective_over, slots, n), slot_power_on(scene, objective_over, slots, n))
        })
        .collect()
}

impl Metrics {
    /// mAEE, mACT and APC of `ues` UEs from each slot's (Bob, rate in bit/s, both UAVs'
    /// propulsion power in W); the planner's and the twin's figures both come from here.
    pub fn of_slots(ues: usize, slots: impl ExactSizeIterator<Item = (usize, f64, f64)>) -> Metrics {
        Metrics::of_slots_among(&vec![true; ues], slots)
    }

    /// [`Metrics::of_slots`] with the minima over the UEs `among` holds true (a UE that
    /// leaves the mission is out of them).
    pub fn of_slots_among(among: &[bool], slots: impl ExactSizeIterator<Item = (usize, f64, f64)>) -> Metrics {
        let (n, ues) = (slots.len().max(1) as f64, among.len());
        Metrics::summed(n, (vec![0.0; ues], vec![0.0; ues], 0.0), slots, among)
    }

    /// The whole mission's metrics of a leg's slots: `leg`'s sums before it, then these.
    pub fn after(leg: &Leg, ues: usize, slots: impl Iterator<Item = (usize, f64, f64)>) -> Metrics {
        let n = leg.mission_slots.max(1) as f64;
        let share = |sums: &[f64]| (0..ues).map(|k| sums.get(k).copied().unwrap_or(0.0) / n).collect();
        let before = (share(&leg.efficiency_before), share(&leg.rate_before), leg.power_before / n);
        Metrics::summed(n, before, slots, &vec![true; ues])
    }

    /// The metrics of `slots` added, each over `n`, to the per-UE efficiencies and rates and
    /// the power already summed; the minima over the UEs `among` holds true.
    fn summed(
        n: f64,
        (mut aee, mut act, mut power): (Vec<f64>, Vec<f64>, f64),
        slots: impl Iterator<Item = (usize, f64, f64)>,
        among: &[bool],
    ) -> Metrics {
        let ues = aee.len();
        for (ue, rate, p) in slots {
            if ue < ues {
                aee[ue] += rate / p / n;
                act[ue] += rate / n;
            }
            power += p / n;
        }
        let kept = |x: &[f64]| x.iter().copied().enumerate().filter(|&(k, _)| among[k]).collect::<Vec<_>>();
        let (worst_ue, maee) = kept(&aee).into_iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap_or((0, 0.0));
        let mact_bps = kept(&act).into_iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
        Metrics { maee, mact_bps: if mact_bps.is_finite() { mact_bps } else { 0.0 }, apc_w: power, worst_ue }
    }
}
