//! The planner's settings (`[solver]` in a scene): every tolerance, schedule and factor the
//! planner uses, each with a named default. Plain data below the scene: nothing here knows
//! the planner.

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

/// Planner tolerances and limits, each with a named default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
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
    /// Trajectory blocks: `"joint"` (with the log-powers) or `"paper"` ((P4.2)/(P5.2)).
    pub blocks: BlockForm,
    /// Initial points planned from, in parallel: the circles first, then tours.
    pub starts: usize,
    /// Race the starts: after each outer iteration, stop a start whose last iteration gained
    /// less than `race_margin` (a fraction) and whose mAEE would have to grow by more than
    /// `race_margin` to reach the leader's.
    pub race: bool,
    pub race_margin: f64,
    /// The IRS leakage in the covertness constraint: `"bound"` (L²) or `"exact"`.
    pub covertness: Covertness,
    /// Sub-problem III: `"aligned"` (closed form) or `"sdr"` (Algorithm 1).
    pub beam: Beam,
    /// Where covertness must hold: over each slot's motion, through its mean gains
    /// (`"slot_mean"`) or every instant's worst over the slot's ball (`"slot"`), or at the
    /// waypoints (`"waypoint"`, the paper's).
    pub covert_over: CovertOver,
    /// UAV position error, m, that covertness is planned against beyond what the twin's own
    /// flight deviates (wind, navigation): every slot's C7 holds for any displacement of
    /// both UAVs up to this from the planned positions (worst-case array factor and path
    /// losses, [`crate::links::Worst`]), on top of the slot's travel and the flight's
    /// deviation where covertness is over the slot. 0: nothing beyond.
    pub position_margin_m: f64,
    /// Scheduling and power: `"separate"` (P1.1, then P2) or `"joint"` (Appendix A, P̃3.1).
    pub schedule_power: SchedulePower,
    /// P̃3.1's SCA: steps at most, and the relative gain of its objective at which it stops
    /// once the schedule is binary.
    pub schedule_power_max_steps: usize,
    pub schedule_power_tolerance: f64,
    /// Algorithm 1: the rank penalty μ₀, its growth ϱ per step and its cap μ_max; the
    /// rank-one tolerance on λ_{L−1}/λ_L; steps at most; Gaussian draws when it stays open.
    pub beam_penalty_start: f64,
    pub beam_penalty_growth: f64,
    pub beam_penalty_max: f64,
    pub beam_rank_tolerance: f64,
    pub beam_max_steps: usize,
    pub beam_randomisations: usize,
    /// Trust region of the trajectory blocks on each coordinate, m: first, largest, smallest.
    pub trust_initial_m: f64,
    pub trust_max_m: f64,
    pub trust_min_m: f64,
    /// Factors applied to the trust region after a kept and after a rejected step.
    pub trust_grow: f64,
    pub trust_shrink: f64,
    /// Trust region of the joint blocks on ln p_a and ln p̂_j at `trust_initial_m`; it scales
    /// with the position trust region.
    pub trust_log_power: f64,
    /// Where the planner puts p_a at its covert cap, it stays this fraction below, so the
    /// next block starts strictly inside and its conic program keeps an interior.
    pub covert_slack: f64,
    /// Relative margin by which the linearised covertness and safety constraints of the
    /// trajectory blocks are tightened.
    pub linear_margin: f64,
    /// Relative margin by which the trajectory programs tighten v_max and a_max, so that
    /// velocities recomputed from solved positions keep within the limits.
    pub kinematic_margin: f64,
    /// Scheduling (P1.1) penalty: μ₀, growth per step, binary tolerance, steps at most.
    pub penalty_start: f64,
    pub penalty_growth: f64,
    pub binary_tolerance: f64,
    pub max_penalty_steps: usize,
    /// The paper-form power SCA stops at this relative gain.
    pub paper_power_tolerance: f64,
    /// clarabel: interior-point iterations at most, and its feasibility and gap tolerances.
    pub clarabel_max_iter: u32,
    pub clarabel_tol_feas: f64,
    pub clarabel_tol_gap: f64,
    /// The trajectory blocks' SCA steps end at this relative gap (or at `clarabel_tol_gap`):
    /// each step is checked with the true formulas and the loop stops at 10⁻³ of mAEE, so
    /// the last digits of a step's program buy nothing.
    pub clarabel_step_gap_rel: f64,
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
    /// overrides alike): the first field out of its range.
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
        positive("trust_initial_m", s.trust_initial_m)?;
        positive("trust_min_m", s.trust_min_m)?;
        if !(s.trust_max_m >= s.trust_initial_m && s.trust_initial_m >= s.trust_min_m) {
            return Err(err(
                "trust_max_m",
                format!(
                    "needs trust_min_m ≤ trust_initial_m ≤ trust_max_m, got {} ≤ {} ≤ {}",
                    s.trust_min_m, s.trust_initial_m, s.trust_max_m
                ),
            ));
        }
        if !(s.trust_grow >= 1.0 && s.trust_grow.is_finite()) {
            return Err(err("trust_grow", format!("must be at least 1, got {}", s.trust_grow)));
        }
        if !(s.trust_shrink > 0.0 && s.trust_shrink < 1.0) {
            return Err(err("trust_shrink", format!("must lie in (0, 1), got {}", s.trust_shrink)));
        }
        positive("trust_log_power", s.trust_log_power)?;
        for (field, v) in [("covert_slack", s.covert_slack), ("linear_margin", s.linear_margin)] {
            if !(v > 0.0 && v < 0.1) {
                return Err(err(field, format!("must lie in (0, 0.1), got {v}")));
            }
        }
        if !(s.kinematic_margin > 0.0 && s.kinematic_margin < 0.5) {
            return Err(err("kinematic_margin", format!("must lie in (0, 0.5), got {}", s.kinematic_margin)));
        }
        positive("penalty_start", s.penalty_start)?;
        growth("penalty_growth", s.penalty_growth)?;
        positive("binary_tolerance", s.binary_tolerance)?;
        count("max_penalty_steps", s.max_penalty_steps, MAX_ITERATIONS)?;
        // Algorithm 1 (the SDR beam block).
        positive("beam_penalty_start", s.beam_penalty_start)?;
        growth("beam_penalty_growth", s.beam_penalty_growth)?;
        positive("beam_penalty_max", s.beam_penalty_max)?;
        if s.beam_penalty_max < s.beam_penalty_start {
            return Err(err(
                "beam_penalty_max",
                format!("must be at least beam_penalty_start ({}), got {}", s.beam_penalty_start, s.beam_penalty_max),
            ));
        }
        if !(s.beam_rank_tolerance > 0.0 && s.beam_rank_tolerance < 1.0) {
            return Err(err(
                "beam_rank_tolerance",
                format!("must lie in (0, 1) (a ratio of eigenvalues, λ_(L−1)/λ_L), got {}", s.beam_rank_tolerance),
            ));
        }
        count("beam_max_steps", s.beam_max_steps, MAX_ITERATIONS)?;
        count("beam_randomisations", s.beam_randomisations, MAX_RANDOMISATIONS)?;
        check_position_margin(s.position_margin_m).map_err(|e| err("position_margin_m", e))?;
        count("schedule_power_max_steps", s.schedule_power_max_steps, MAX_ITERATIONS)?;
        positive("schedule_power_tolerance", s.schedule_power_tolerance)?;
        positive("paper_power_tolerance", s.paper_power_tolerance)?;
        count("clarabel_max_iter", s.clarabel_max_iter as usize, MAX_ITERATIONS)?;
        positive("clarabel_tol_feas", s.clarabel_tol_feas)?;
        positive("clarabel_tol_gap", s.clarabel_tol_gap)?;
        positive("clarabel_step_gap_rel", s.clarabel_step_gap_rel)?;
        Ok(())
    }

    /// clarabel's limits.
    pub fn limits(&self) -> crate::conic::Limits {
        crate::conic::Limits {
            max_iter: self.clarabel_max_iter,
            tol_feas: self.clarabel_tol_feas,
            tol_gap: self.clarabel_tol_gap,
            tol_gap_rel: self.clarabel_tol_gap,
        }
    }

    /// clarabel's limits for a trajectory block's SCA step.
    pub fn step_limits(&self) -> crate::conic::Limits {
        crate::conic::Limits { tol_gap_rel: self.clarabel_step_gap_rel, ..self.limits() }
    }

    pub const DEFAULT_OUTER_TOLERANCE: f64 = 0.1;
    pub const DEFAULT_INNER_TOLERANCE: f64 = 1e-3;
    pub const DEFAULT_MAX_OUTER_ITERATIONS: usize = 20;
    pub const DEFAULT_MAX_INNER_ITERATIONS: usize = 30;
    pub const DEFAULT_STARTS: usize = 4;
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
            blocks: BlockForm::Joint,
            starts: Self::DEFAULT_STARTS,
            race: true,
            race_margin: 0.25,
            covertness: Covertness::Bound,
            beam: Beam::Aligned,
            covert_over: CovertOver::SlotMean,
            position_margin_m: 0.0,
            schedule_power: SchedulePower::Separate,
            schedule_power_max_steps: 60,
            schedule_power_tolerance: 1e-4,
            beam_penalty_start: 0.01,
            beam_penalty_growth: 3.0,
            beam_penalty_max: 100.0,
            beam_rank_tolerance: 1e-4,
            beam_max_steps: 4,
            beam_randomisations: 64,
            trust_initial_m: 40.0,
            trust_max_m: 120.0,
            trust_min_m: 0.05,
            trust_grow: 1.5,
            trust_shrink: 0.5,
            trust_log_power: 1.0,
            covert_slack: 1e-4,
            linear_margin: 1e-6,
            kinematic_margin: 1e-4,
            penalty_start: 1e-2,
            penalty_growth: 3.0,
            binary_tolerance: 1e-6,
            max_penalty_steps: 25,
            paper_power_tolerance: 1e-6,
            clarabel_max_iter: 200,
            clarabel_tol_feas: 1e-6,
            clarabel_tol_gap: 1e-6,
            clarabel_step_gap_rel: 1e-4,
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
