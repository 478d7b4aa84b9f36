//! The planner's settings (`[solver]` in a scene): every tolerance, schedule and factor the
//! planner uses, each with a named default. The outer loop's and the formulation's settings
//! sit at the top; the rest in groups that the stages take whole (the trust region, the
//! binaries' penalty, Appendix A's block, Algorithm 1, the margins, the conic solver), each
//! with its own defaults and check. The file keeps one flat table ([`SolverFile`]). Plain
//! data below the scene: nothing here knows the planner.

use serde::{Deserialize, Serialize};

/// Which formulation of sub-problem II the planner solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum PowerForm {
    /// p_a = cap·p̂_j substituted: one concave program, one solve.
    #[default]
    Exact,
    /// The paper's (P2.2) SCA.
    Paper,
}

/// Which trajectory blocks the planner runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum BlockForm {
    /// Each trajectory block also carries both log-powers, so a UAV may move where the covert
    /// cap rises and take the power with it (beyond the paper).
    #[default]
    Joint,
    /// The paper's (P4.2)/(P5.2) with the powers held fixed.
    Paper,
}

/// What the covertness constraint (C7) takes for the IRS leakage toward each Willie.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Covertness {
    /// The paper's bound |e_mᴴΦe_a|² ≤ L² (C7~): holds for any phases and any Willie
    /// position error.
    #[default]
    Bound,
    /// The exact array factor |e_mᴴΦe_a|² of the slot's phases toward each Willie, from the
    /// Willies' known positions in the far field; held fixed within a trajectory block and
    /// re-evaluated after it.
    Exact,
}

/// Where covertness must hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum CovertOver {
    /// Over the whole slot, as the radiometer integrates it while both UAVs move, through
    /// the slot's mean gains: the path losses bounded from how the slot's positions spread
    /// about the waypoint (second order in the slot's travel), line of sight and the array
    /// factor at their worst over the slot's ball ([`crate::links::Judging::planned`]).
    #[default]
    #[serde(rename = "slot_mean")]
    #[value(name = "slot_mean")]
    SlotMean,
    /// Over the whole slot, every gain at its worst over a ball about the waypoint that
    /// holds the slot's travel and the flight's deviation: every instant covert, at a price
    /// first order in the travel (this tool's default before plan format 4).
    Slot,
    /// At the waypoints only (the paper's reading, and this tool's before format 3): a plan
    /// that is not safe in flight, kept to reproduce the paper.
    Waypoint,
}

/// Over which window the objective counts each slot: Bob's rate R^lb and both UAVs'
/// propulsion power, hence mAEE, mACT and APC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum ObjectiveOver {
    /// Their means over the slot's window [t_n − δt/2, t_n + δt/2], the one a radiometer
    /// integrates and covertness is judged over: the rate over the slot's planned path (the
    /// scene's `slot_samples` instants) with the slot's phases held while the UIRS moves,
    /// the power half at v[n−1] (hovering before the mission) and half at v[n]; what the
    /// twin flies (format 5 on). Not the default: over draws of campus's UEs its TD plans fell
    /// (docs/notes/2026-12-25-results-notebook.md, "Bob's rate and the power over the slot's window").
    #[serde(rename = "slot_mean")]
    #[value(name = "slot_mean")]
    SlotMean,
    /// The paper's model, and the default: the rate at the waypoint with the beam aligned
    /// there (its mean only in a slot where a building blocks or frees one of Bob's links for
    /// part of it), the power at the slot's velocity v[n] (the window [t_n, t_{n+1}]). The
    /// twin's flown rate pays for the beam's drift within the slot, which this does not count.
    #[default]
    Waypoint,
}

/// How sub-problem III chooses the IRS phases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Beam {
    /// Co-phased toward Bob in closed form (eq. IRSbeamforming_opt), inside every block.
    #[default]
    Aligned,
    /// Also a beam block per outer iteration: the SDR of P3 with the rank-penalty SCA of
    /// Algorithm 1, Willie-aware (needs the `sdr` build feature).
    Sdr,
}

/// How user scheduling and the powers are designed in the BSCA loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum SchedulePower {
    /// Scheduling (P1.1) and power (P2) as two blocks.
    #[default]
    Separate,
    /// One block: Appendix A's joint program (P̃3.1), with Lemma xy's bounds on the bilinear
    /// terms and the penalty on the relaxed binaries.
    Joint,
}

/// Planner tolerances and limits, each with a named default: the outer loop's, the choices
/// of formulation, and the groups each stage takes whole. `[solver]` keeps one flat table
/// (the groups' keys carry their prefix: `trust_initial_m`, `beam_max_steps`, …), read and
/// written through [`SolverFile`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "SolverFile", into = "SolverFile")]
pub struct SolverSettings {
    /// ε_o: stop the outer BSCA loop when mAEE grows by less than this fraction.
    pub outer_tolerance: f64,
    /// ε_r: stop Algorithm 3 (UIRS trajectory) at this relative change.
    pub uirs_tolerance: f64,
    /// ε_j: stop Algorithm 2 (UCJ trajectory) at this relative change.
    pub ucj_tolerance: f64,
    pub max_outer_iterations: usize,
    /// SCA steps per trajectory block (and per paper-form power block), at most.
    pub max_inner_iterations: usize,
    /// Seed of the initial point's random schedule (E13).
    pub seed: u64,
    /// Sub-problem II: `"exact"` (one solve) or `"paper"` ((P2.2) SCA).
    pub power_form: PowerForm,
    /// The paper-form power SCA stops at this relative gain.
    pub paper_power_tolerance: f64,
    /// Trajectory blocks: `"joint"` (with the log-powers) or `"paper"` ((P4.2)/(P5.2)).
    pub blocks: BlockForm,
    /// Initial points planned from, in parallel: the circles first, then tours.
    pub starts: usize,
    /// Race the starts: after each outer iteration, stop a start whose last iteration gained
    /// less than `race_margin` (a fraction) and whose mAEE would have to grow by more than
    /// `race_margin` to reach the leader's.
    pub race: bool,
    pub race_margin: f64,
    /// Coarse to fine: a mission of at least twice this many slots is planned first on a
    /// grid of half as many (halved again while it keeps this many), each grid's plan lifted
    /// onto the next and polished there (`planner::coarse`); 0 plans on the mission's grid only.
    pub coarse_slots: usize,
    /// The IRS leakage in the covertness constraint: `"bound"` (L²) or `"exact"`.
    pub covertness: Covertness,
    /// Sub-problem III: `"aligned"` (closed form) or `"sdr"` (Algorithm 1).
    pub beam: Beam,
    /// Where covertness must hold: over each slot's motion, through its mean gains
    /// (`"slot_mean"`) or every instant's worst over the slot's ball (`"slot"`), or at the
    /// waypoints (`"waypoint"`, the paper's).
    pub covert_over: CovertOver,
    /// Over which window the objective counts each slot's rate and power: the slot's own
    /// (`"slot_mean"`) or the paper's (`"waypoint"`).
    pub objective_over: ObjectiveOver,
    /// UAV position error, m, that covertness is planned against beyond what the twin's own
    /// flight deviates (wind, navigation): every slot's C7 holds for any displacement of
    /// both UAVs up to this from the planned positions (worst-case array factor and path
    /// losses, [`crate::links::Worst`]), on top of the slot's travel and the flight's
    /// deviation where covertness is over the slot. 0: nothing beyond.
    pub position_margin_m: f64,
    /// Scheduling and power: `"separate"` (P1.1, then P2) or `"joint"` (Appendix A, P̃3.1).
    pub schedule_power: SchedulePower,
    /// The trajectory blocks' trust region (`trust_*`).
    pub trust: TrustSettings,
    /// The penalty on relaxed binaries of P1.1 and P̃3.1 (`penalty_*`, `binary_tolerance`,
    /// `max_penalty_steps`).
    pub penalty: PenaltySettings,
    /// P̃3.1's SCA (`schedule_power_*`).
    pub joint: JointSettings,
    /// Algorithm 1, the SDR beam block (`beam_*`).
    pub sdr: SdrSettings,
    /// How far inside their limits the planner keeps its constraints (`covert_slack`,
    /// `linear_margin`, `kinematic_margin`).
    pub margins: MarginSettings,
    /// clarabel's limits (`clarabel_*`).
    pub conic: ConicSettings,
}

/// Trust region of the trajectory blocks on each coordinate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrustSettings {
    /// First, largest and smallest, m.
    pub initial_m: f64,
    pub max_m: f64,
    pub min_m: f64,
    /// Factors applied after a kept and after a rejected step.
    pub grow: f64,
    pub shrink: f64,
    /// Trust region of the joint blocks on ln p_a and ln p̂_j at `initial_m`; it scales with
    /// the position trust region.
    pub log_power: f64,
}

/// The penalty that drives relaxed binaries (the schedule of P1.1 and of P̃3.1) to 0 or 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PenaltySettings {
    /// μ₀ and its growth per step.
    pub start: f64,
    pub growth: f64,
    /// A schedule is binary when every entry is this close to 0 or 1.
    pub binary_tolerance: f64,
    /// P1.1's steps at most.
    pub max_steps: usize,
}

/// Appendix A's joint scheduling and power block (P̃3.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSettings {
    /// Steps at most, and the relative gain of its objective at which it stops once the
    /// schedule is binary.
    pub max_steps: usize,
    pub tolerance: f64,
}

/// Algorithm 1 (the SDR beam block).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdrSettings {
    /// The rank penalty μ₀, its growth ϱ per step and its cap μ_max.
    pub penalty_start: f64,
    pub penalty_growth: f64,
    pub penalty_max: f64,
    /// The rank-one tolerance on λ_{L−1}/λ_L.
    pub rank_tolerance: f64,
    /// Steps at most; Gaussian draws when the gap stays open.
    pub max_steps: usize,
    pub randomisations: usize,
}

/// How far inside their limits the planner keeps what it plans.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarginSettings {
    /// Where the planner puts p_a at its covert cap, it stays this fraction below, so the
    /// next block starts strictly inside and its conic program keeps an interior.
    pub covert_slack: f64,
    /// Relative margin by which the linearised covertness and safety constraints of the
    /// trajectory blocks are tightened.
    pub linear: f64,
    /// Relative margin by which the trajectory programs tighten v_max and a_max, so that
    /// velocities recomputed from solved positions keep within the limits.
    pub kinematic: f64,
}

/// clarabel's limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConicSettings {
    /// Interior-point iterations at most, and its feasibility and gap tolerances.
    pub max_iter: u32,
    pub tol_feas: f64,
    pub tol_gap: f64,
    /// The trajectory blocks' SCA steps end at this relative gap (or at `tol_gap`): each step
    /// is checked with the true formulas and the loop stops at 10⁻³ of mAEE, so the last
    /// digits of a step's program buy nothing.
    pub step_gap_rel: f64,
}

/// A setting out of its range: the field (as `[solver]` names it) and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("field `{field}`: {problem}")]
pub struct SettingsError {
    pub field: &'static str,
    pub problem: String,
}

/// Most iterations or steps any loop of the planner may be given, and most Gaussian draws
/// of the SDR's randomisation (each is an L-element beam judged against every Willie).
pub const MAX_ITERATIONS: usize = 10_000;
pub const MAX_RANDOMISATIONS: usize = 100_000;

fn err(field: &'static str, problem: impl Into<String>) -> SettingsError {
    SettingsError { field, problem: problem.into() }
}

fn positive(field: &'static str, x: f64) -> Result<f64, SettingsError> {
    if !x.is_finite() {
        return Err(err(field, format!("must be a finite number, got {x}")));
    }
    if x > 0.0 {
        Ok(x)
    } else {
        Err(err(field, format!("must be positive, got {x}")))
    }
}

/// A count of steps, draws or iterations: at least 1, at most `max` (beyond which a run
/// would not end in any time a user waits for).
fn count(field: &'static str, n: usize, max: usize) -> Result<usize, SettingsError> {
    if n == 0 {
        Err(err(field, "must be at least 1"))
    } else if n > max {
        Err(err(field, format!("must be at most {max}, got {n}")))
    } else {
        Ok(n)
    }
}

/// A factor a penalty grows by per step: more than 1 and finite.
fn growth(field: &'static str, x: f64) -> Result<f64, SettingsError> {
    if x > 1.0 && x.is_finite() {
        Ok(x)
    } else {
        Err(err(field, format!("must be more than 1, got {x}")))
    }
}

impl SolverSettings {
    /// The one check of every setting (the scene's `[solver]` and the command line's
    /// overrides alike): the first field out of its range, the outer loop's first, then
    /// each group's.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let s = self;
        positive("outer_tolerance", s.outer_tolerance)?;
        positive("uirs_tolerance", s.uirs_tolerance)?;
        positive("ucj_tolerance", s.ucj_tolerance)?;
        count("max_outer_iterations", s.max_outer_iterations, MAX_ITERATIONS)?;
        count("max_inner_iterations", s.max_inner_iterations, MAX_ITERATIONS)?;
        check_starts(s.starts).map_err(|e| err("starts", e))?;
        if !(s.race_margin >= 0.0 && s.race_margin <= 1e6) {
            return Err(err(
                "race_margin",
                format!(
                    "must lie in [0, 1e6] (a fraction of the leader's mAEE; `race = false` turns the race off), got {}",
                    s.race_margin
                ),
            ));
        }
        if s.coarse_slots != 0 && !(3..=MAX_COARSE_SLOTS).contains(&s.coarse_slots) {
            return Err(err(
                "coarse_slots",
                format!(
                    "must be 0 (plan on the mission's grid only) or in 3..={MAX_COARSE_SLOTS}, got {}",
                    s.coarse_slots
                ),
            ));
        }
        check_position_margin(s.position_margin_m).map_err(|e| err("position_margin_m", e))?;
        positive("paper_power_tolerance", s.paper_power_tolerance)?;
        s.trust.validate()?;
        s.margins.validate()?;
        s.penalty.validate()?;
        s.sdr.validate()?;
        s.joint.validate()?;
        s.conic.validate()
    }

    /// clarabel's limits.
    pub fn limits(&self) -> crate::conic::Limits {
        self.conic.limits()
    }

    /// clarabel's limits for a trajectory block's SCA step.
    pub fn step_limits(&self) -> crate::conic::Limits {
        self.conic.step_limits()
    }

    pub const DEFAULT_OUTER_TOLERANCE: f64 = 0.1;
    pub const DEFAULT_INNER_TOLERANCE: f64 = 1e-3;
    pub const DEFAULT_MAX_OUTER_ITERATIONS: usize = 20;
    pub const DEFAULT_MAX_INNER_ITERATIONS: usize = 30;
    pub const DEFAULT_STARTS: usize = 4;
    /// The paper scene's N = 300 planned first on 75 and 150 slots: 0.31× the time (150 slots
    /// alone: 0.55×), and over ten draws of its UEs +1.3 % JTCD and +1.1 % TD mAEE on the
    /// mission's grid alone (docs/RESULTS.md, "Speed").
    pub const DEFAULT_COARSE_SLOTS: usize = 75;
}

/// The most slots `coarse_slots` may name.
pub const MAX_COARSE_SLOTS: usize = 1_000_000;

impl TrustSettings {
    pub fn validate(&self) -> Result<(), SettingsError> {
        positive("trust_initial_m", self.initial_m)?;
        positive("trust_min_m", self.min_m)?;
        if !(self.max_m >= self.initial_m && self.initial_m >= self.min_m) {
            return Err(err(
                "trust_max_m",
                format!(
                    "needs trust_min_m ≤ trust_initial_m ≤ trust_max_m, got {} ≤ {} ≤ {}",
                    self.min_m, self.initial_m, self.max_m
                ),
            ));
        }
        if !(self.grow >= 1.0 && self.grow.is_finite()) {
            return Err(err("trust_grow", format!("must be at least 1, got {}", self.grow)));
        }
        if !(self.shrink > 0.0 && self.shrink < 1.0) {
            return Err(err("trust_shrink", format!("must lie in (0, 1), got {}", self.shrink)));
        }
        positive("trust_log_power", self.log_power)?;
        Ok(())
    }
}

impl Default for TrustSettings {
    fn default() -> Self {
        TrustSettings { initial_m: 40.0, max_m: 120.0, min_m: 0.05, grow: 1.5, shrink: 0.5, log_power: 1.0 }
    }
}

impl PenaltySettings {
    pub fn validate(&self) -> Result<(), SettingsError> {
        positive("penalty_start", self.start)?;
        growth("penalty_growth", self.growth)?;
        positive("binary_tolerance", self.binary_tolerance)?;
        count("max_penalty_steps", self.max_steps, MAX_ITERATIONS)?;
        Ok(())
    }
}

impl Default for PenaltySettings {
    fn default() -> Self {
        PenaltySettings { start: 1e-2, growth: 3.0, binary_tolerance: 1e-6, max_steps: 25 }
    }
}

impl JointSettings {
    pub fn validate(&self) -> Result<(), SettingsError> {
        count("schedule_power_max_steps", self.max_steps, MAX_ITERATIONS)?;
        positive("schedule_power_tolerance", self.tolerance)?;
        Ok(())
    }
}

impl Default for JointSettings {
    fn default() -> Self {
        JointSettings { max_steps: 60, tolerance: 1e-4 }
    }
}

impl SdrSettings {
    pub fn validate(&self) -> Result<(), SettingsError> {
        positive("beam_penalty_start", self.penalty_start)?;
        growth("beam_penalty_growth", self.penalty_growth)?;
        positive("beam_penalty_max", self.penalty_max)?;
        if self.penalty_max < self.penalty_start {
            return Err(err(
                "beam_penalty_max",
                format!("must be at least beam_penalty_start ({}), got {}", self.penalty_start, self.penalty_max),
            ));
        }
        if !(self.rank_tolerance > 0.0 && self.rank_tolerance < 1.0) {
            return Err(err(
                "beam_rank_tolerance",
                format!("must lie in (0, 1) (a ratio of eigenvalues, λ_(L−1)/λ_L), got {}", self.rank_tolerance),
            ));
        }
        count("beam_max_steps", self.max_steps, MAX_ITERATIONS)?;
        count("beam_randomisations", self.randomisations, MAX_RANDOMISATIONS)?;
        Ok(())
    }
}

impl Default for SdrSettings {
    fn default() -> Self {
        SdrSettings {
            penalty_start: 0.01,
            penalty_growth: 3.0,
            penalty_max: 100.0,
            rank_tolerance: 1e-4,
            max_steps: 4,
            randomisations: 64,
        }
    }
}

impl MarginSettings {
    pub fn validate(&self) -> Result<(), SettingsError> {
        for (field, v) in [("covert_slack", self.covert_slack), ("linear_margin", self.linear)] {
            if !(v > 0.0 && v < 0.1) {
                return Err(err(field, format!("must lie in (0, 0.1), got {v}")));
            }
        }
        if !(self.kinematic > 0.0 && self.kinematic < 0.5) {
            return Err(err("kinematic_margin", format!("must lie in (0, 0.5), got {}", self.kinematic)));
        }
        Ok(())
    }
}

impl Default for MarginSettings {
    fn default() -> Self {
        MarginSettings { covert_slack: 1e-4, linear: 1e-6, kinematic: 1e-4 }
    }
}

impl ConicSettings {
    pub fn validate(&self) -> Result<(), SettingsError> {
        count("clarabel_max_iter", self.max_iter as usize, MAX_ITERATIONS)?;
        positive("clarabel_tol_feas", self.tol_feas)?;
        positive("clarabel_tol_gap", self.tol_gap)?;
        positive("clarabel_step_gap_rel", self.step_gap_rel)?;
        Ok(())
    }

    /// clarabel's limits.
    pub fn limits(&self) -> crate::conic::Limits {
        crate::conic::Limits {
            max_iter: self.max_iter,
            tol_feas: self.tol_feas,
            tol_gap: self.tol_gap,
            tol_gap_rel: self.tol_gap,
        }
    }

    /// clarabel's limits for a trajectory block's SCA step.
    pub fn step_limits(&self) -> crate::conic::Limits {
        crate::conic::Limits { tol_gap_rel: self.step_gap_rel, ..self.limits() }
    }
}

impl Default for ConicSettings {
    fn default() -> Self {
        ConicSettings { max_iter: 200, tol_feas: 1e-6, tol_gap: 1e-6, step_gap_rel: 1e-4 }
    }
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            outer_tolerance: Self::DEFAULT_OUTER_TOLERANCE,
            uirs_tolerance: Self::DEFAULT_INNER_TOLERANCE,
            ucj_tolerance: Self::DEFAULT_INNER_TOLERANCE,
            max_outer_iterations: Self::DEFAULT_MAX_OUTER_ITERATIONS,
            max_inner_iterations: Self::DEFAULT_MAX_INNER_ITERATIONS,
            seed: 1,
            power_form: PowerForm::Exact,
            paper_power_tolerance: 1e-6,
            blocks: BlockForm::Joint,
            starts: Self::DEFAULT_STARTS,
            race: true,
            race_margin: 0.25,
            coarse_slots: Self::DEFAULT_COARSE_SLOTS,
            covertness: Covertness::Bound,
            beam: Beam::Aligned,
            covert_over: CovertOver::SlotMean,
            objective_over: ObjectiveOver::Waypoint,
            position_margin_m: 0.0,
            schedule_power: SchedulePower::Separate,
            trust: TrustSettings::default(),
            penalty: PenaltySettings::default(),
            joint: JointSettings::default(),
            sdr: SdrSettings::default(),
            margins: MarginSettings::default(),
            conic: ConicSettings::default(),
        }
    }
}

/// `[solver]` as a scene (and a plan's `solver`) writes it: one flat table, each group's keys
/// with the group's prefix, every key optional (its default where absent), an unknown key
/// refused by name. Only the conversions below know both shapes.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverFile {
    outer_tolerance: f64,
    uirs_tolerance: f64,
    ucj_tolerance: f64,
    max_outer_iterations: usize,
    max_inner_iterations: usize,
    seed: u64,
    power_form: PowerForm,
    blocks: BlockForm,
    starts: usize,
    race: bool,
    race_margin: f64,
    coarse_slots: usize,
    covertness: Covertness,
    beam: Beam,
    covert_over: CovertOver,
    objective_over: ObjectiveOver,
    position_margin_m: f64,
    schedule_power: SchedulePower,
    schedule_power_max_steps: usize,
    schedule_power_tolerance: f64,
    beam_penalty_start: f64,
    beam_penalty_growth: f64,
    beam_penalty_max: f64,
    beam_rank_tolerance: f64,
    beam_max_steps: usize,
    beam_randomisations: usize,
    trust_initial_m: f64,
    trust_max_m: f64,
    trust_min_m: f64,
    trust_grow: f64,
    trust_shrink: f64,
    trust_log_power: f64,
    covert_slack: f64,
    linear_margin: f64,
    kinematic_margin: f64,
    penalty_start: f64,
    penalty_growth: f64,
    binary_tolerance: f64,
    max_penalty_steps: usize,
    paper_power_tolerance: f64,
    clarabel_max_iter: u32,
    clarabel_tol_feas: f64,
    clarabel_tol_gap: f64,
    clarabel_step_gap_rel: f64,
}

impl Default for SolverFile {
    fn default() -> Self {
        SolverSettings::default().into()
    }
}

impl From<SolverFile> for SolverSettings {
    fn from(f: SolverFile) -> Self {
        SolverSettings {
            outer_tolerance: f.outer_tolerance,
            uirs_tolerance: f.uirs_tolerance,
            ucj_tolerance: f.ucj_tolerance,
            max_outer_iterations: f.max_outer_iterations,
            max_inner_iterations: f.max_inner_iterations,
            seed: f.seed,
            power_form: f.power_form,
            paper_power_tolerance: f.paper_power_tolerance,
            blocks: f.blocks,
            starts: f.starts,
            race: f.race,
            race_margin: f.race_margin,
            coarse_slots: f.coarse_slots,
            covertness: f.covertness,
            beam: f.beam,
            covert_over: f.covert_over,
            objective_over: f.objective_over,
            position_margin_m: f.position_margin_m,
            schedule_power: f.schedule_power,
            trust: TrustSettings {
                initial_m: f.trust_initial_m,
                max_m: f.trust_max_m,
                min_m: f.trust_min_m,
                grow: f.trust_grow,
                shrink: f.trust_shrink,
                log_power: f.trust_log_power,
            },
            penalty: PenaltySettings {
                start: f.penalty_start,
                growth: f.penalty_growth,
                binary_tolerance: f.binary_tolerance,
                max_steps: f.max_penalty_steps,
            },
            joint: JointSettings { max_steps: f.schedule_power_max_steps, tolerance: f.schedule_power_tolerance },
            sdr: SdrSettings {
                penalty_start: f.beam_penalty_start,
                penalty_growth: f.beam_penalty_growth,
                penalty_max: f.beam_penalty_max,
                rank_tolerance: f.beam_rank_tolerance,
                max_steps: f.beam_max_steps,
                randomisations: f.beam_randomisations,
            },
            margins: MarginSettings {
                covert_slack: f.covert_slack,
                linear: f.linear_margin,
                kinematic: f.kinematic_margin,
            },
            conic: ConicSettings {
                max_iter: f.clarabel_max_iter,
                tol_feas: f.clarabel_tol_feas,
                tol_gap: f.clarabel_tol_gap,
                step_gap_rel: f.clarabel_step_gap_rel,
            },
        }
    }
}

impl From<SolverSettings> for SolverFile {
    fn from(s: SolverSettings) -> Self {
        let SolverSettings { trust, penalty, joint, sdr, margins, conic, .. } = s;
        SolverFile {
            outer_tolerance: s.outer_tolerance,
            uirs_tolerance: s.uirs_tolerance,
            ucj_tolerance: s.ucj_tolerance,
            max_outer_iterations: s.max_outer_iterations,
            max_inner_iterations: s.max_inner_iterations,
            seed: s.seed,
            power_form: s.power_form,
            blocks: s.blocks,
            starts: s.starts,
            race: s.race,
            race_margin: s.race_margin,
            coarse_slots: s.coarse_slots,
            covertness: s.covertness,
            beam: s.beam,
            covert_over: s.covert_over,
            objective_over: s.objective_over,
            position_margin_m: s.position_margin_m,
            schedule_power: s.schedule_power,
            schedule_power_max_steps: joint.max_steps,
            schedule_power_tolerance: joint.tolerance,
            beam_penalty_start: sdr.penalty_start,
            beam_penalty_growth: sdr.penalty_growth,
            beam_penalty_max: sdr.penalty_max,
            beam_rank_tolerance: sdr.rank_tolerance,
            beam_max_steps: sdr.max_steps,
            beam_randomisations: sdr.randomisations,
            trust_initial_m: trust.initial_m,
            trust_max_m: trust.max_m,
            trust_min_m: trust.min_m,
            trust_grow: trust.grow,
            trust_shrink: trust.shrink,
            trust_log_power: trust.log_power,
            covert_slack: margins.covert_slack,
            linear_margin: margins.linear,
            kinematic_margin: margins.kinematic,
            penalty_start: penalty.start,
            penalty_growth: penalty.growth,
            binary_tolerance: penalty.binary_tolerance,
            max_penalty_steps: penalty.max_steps,
            paper_power_tolerance: s.paper_power_tolerance,
            clarabel_max_iter: conic.max_iter,
            clarabel_tol_feas: conic.tol_feas,
            clarabel_tol_gap: conic.tol_gap,
            clarabel_step_gap_rel: conic.step_gap_rel,
        }
    }
}

/// Most starts a scene may ask for (each is a whole BSCA run).
pub const MAX_STARTS: usize = 64;

/// Whether `n` starts may be asked for (the scene's `solver.starts` and `--starts` alike).
pub fn check_starts(n: usize) -> Result<usize, String> {
    if (1..=MAX_STARTS).contains(&n) {
        Ok(n)
    } else {
        Err(format!("must lie in 1..={MAX_STARTS}, got {n}"))
    }
}

/// Largest UAV position margin, m.
pub const MAX_POSITION_MARGIN_M: f64 = 100.0;

/// Whether `r` may be asked for as `solver.position_margin_m` (the scene's and
/// `--position-margin` alike).
pub fn check_position_margin(r: f64) -> Result<f64, String> {
    if (0.0..=MAX_POSITION_MARGIN_M).contains(&r) {
        Ok(r)
    } else {
        Err(format!("must lie in [0, {MAX_POSITION_MARGIN_M}] m, got {r}"))
    }
}
