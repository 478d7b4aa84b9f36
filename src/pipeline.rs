//! The one pipeline the commands and the sweep share: scene → plan → verify → fly → report,
//! each stage's output handed to an [`Outputs`] as soon as it exists (the recording is made
//! from the result, by the caller that wants one).

use crate::io::WriteError;
use crate::plan::{Plan, Scheme};
use crate::planner::{self, Observer, PlanError};
use crate::scene::Scene;
use crate::settings::SolverSettings;
use crate::twin::{self, flight::Flight, Options, Report, TwinError};
use crate::verify::{self, Verification};

/// Whether, and which plans, the pipeline flies.
#[derive(Debug, Clone, Copy)]
pub enum Fly {
    /// Plan and verify only.
    No,
    /// Fly a plan that passes `verify`; one that fails is reported, not flown.
    Verified(Options),
    /// Fly whatever was planned: the twin refuses a plan that fails `verify` unless
    /// `Options::allow_violations`.
    Always(Options),
}

/// Where the stages' outputs go as they are made (files, for the commands and the sweep).
pub trait Outputs {
    fn plan(&mut self, plan: &Plan) -> Result<(), WriteError>;
    fn report(&mut self, report: &Report) -> Result<(), WriteError>;
}

/// Outputs that go nowhere (a caller that only wants the values).
pub struct Discard;

impl Outputs for Discard {
    fn plan(&mut self, _: &Plan) -> Result<(), WriteError> {
        Ok(())
    }
    fn report(&mut self, _: &Report) -> Result<(), WriteError> {
        Ok(())
    }
}

/// Why the pipeline stopped, by stage (a plan the twin refuses is a [`Run`] whose `flown`
/// says why).
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    #[error("plan: {0}")]
    Plan(#[from] PlanError),
    /// An output that could not be written.
    #[error("{0}")]
    Output(#[from] WriteError),
}

/// What the stages produced.
pub struct Run {
    pub plan: Plan,
    pub verification: Verification,
    /// The report and the flight where the plan was flown, or why the twin refused it.
    pub flown: Option<Result<(Report, Flight), TwinError>>,
}

/// One scene through the stages.
pub struct Pipeline<'a> {
    pub scene: &'a Scene,
    /// How to plan it (the scene file's `[solver]`, with any overrides).
    pub solver: &'a SolverSettings,
    pub scheme: Scheme,
    pub fly: Fly,
}

impl Pipeline<'_> {
    /// Plans (observers watch the BSCA), verifies, and flies as [`Fly`] says, calling
    /// `progress(slots done, slots)` while the twin evaluates.
    pub fn run(
        &self,
        observers: &mut [&mut dyn Observer],
        progress: &(dyn Fn(usize, usize) + Sync),
        outputs: &mut dyn Outputs,
    ) -> Result<Run, PipelineError> {
        let plan = planner::plan(self.scene, self.solver, self.scheme, observers)?;
        outputs.plan(&plan)?;
        let verification = verify::verify(self.scene, &plan);
        let options = match self.fly {
            Fly::No => None,
            Fly::Verified(o) => verification.passed.then_some(o),
            Fly::Always(o) => Some(o),
        };
        let flown = options.map(|o| twin::simulate_verified(self.scene, &plan, &verification, o, progress));
        if let Some(Ok((report, _))) = &flown {
            outputs.report(report)?;
        }
        Ok(Run { plan, verification, flown })
    }
}

/// What `plan` says of a plan made covert at its waypoints only: within each slot both UAVs
/// move up to v_max·δt/2 while the slot's phases stay put, so the leakage a radiometer
/// integrates over the slot can exceed the limit (with the exact array factor, by far).
pub fn margin_note(scene: &Scene, solver: &SolverSettings) -> Option<String> {
    (solver.covert_over == crate::settings::CovertOver::Waypoint).then(|| {
        format!(
            "NOT SAFE IN FLIGHT: covert at the waypoints only (solver.covert_over = \"waypoint\"); within each slot the UAVs move up to {:.3} m (and the twin's reference up to {:.4} m off the path) while the slot's phases stay put, so a Willie's slot-averaged leakage can exceed the covert limit{}; plan with --covert-over slot_mean (the default) for covertness as flown",
            scene.slot_travel_m(),
            scene.waypoint_deviation_m(),
            if solver.covertness == crate::settings::Covertness::Exact { " (with the exact array factor, by up to several times)" } else { "" }
        )
    })
}

/// What `plan` and `run` say of a plan whose mAEE is 0: some UE is served in no slot that
/// carries rate, so the plan is valid and worth nothing. In a city it says why, from the
/// windows ([`crate::windows`]): the UE has no window at all, or windows at none of which the
/// UCJ can jam every Willie (the scene cannot serve it covertly), or windows with serving
/// pairs too far from the starts for the mission, or windows with serving pairs that the
/// planner missed.
pub fn zero_note(scene: &Scene, plan: &Plan) -> Option<String> {
    (plan.metrics.maee <= 0.0).then(|| {
        let k = plan.metrics.worst_ue;
        let slots = plan.slots.iter().filter(|s| s.ue == k).count();
        let live = (0..plan.slots.len()).filter(|&n| plan.slots[n].ue == k && crate::plan::slot_rate_on(scene, plan.solver.objective_over, &plan.slots, n) > 0.0).count();
        let why = if scene.buildings.is_empty() { String::new() } else { format!(" ({})", diagnosis(scene, &plan.solver, k)) };
        format!("mAEE is 0: UE {k} is scheduled in {slots} slots, of which {live} carry rate{why}; the plan is covert and worth nothing")
    })
}

/// Why a city leaves UE `k` unserved, from its windows.
pub fn diagnosis(scene: &Scene, solver: &SolverSettings, k: usize) -> String {
    let windows = crate::windows::Windows::of(scene, solver);
    let z = windows.uirs.altitude_m;
    let mission = scene.slot_time(scene.slots - 1);
    match windows.reach(scene)[k] {
        crate::windows::Reach::NoWindow => format!("UE {k} has no window: no place at the UIRS's altitude ({z} m) inside the zone sees both the AP and UE {k} with the planner's margin ({:.2} m); the scene cannot serve it", windows.margin_m),
        crate::windows::Reach::NoJammerPlace { windows: w } => format!("UE {k} has {w} window places at the UIRS's altitude ({z} m), but at none of them can the UCJ jam every Willie that hears the UIRS; the scene cannot serve it covertly"),
        crate::windows::Reach::OutOfReach { windows: w, pairs, round_trip_s } => format!(
            "UE {k} has {w} window places at the UIRS's altitude ({z} m), {pairs} of them with a UCJ place that jams every Willie heard there, but the nearest is a round trip of at least {round_trip_s:.1} s from the UAVs' starts at their speed and acceleration limits, longer than the mission's {mission:.1} s; the scene cannot serve it in this mission"
        ),
        crate::windows::Reach::Served { windows: w, pairs, round_trip_s } => format!(
            "UE {k} has {w} window places at the UIRS's altitude ({z} m), {pairs} of them with a UCJ place that jams every Willie heard there, the nearest a round trip of at least {round_trip_s:.1} s of the mission's {mission:.1} s: the planner missed them"
        ),
    }
}

/// Writes the plan to one file (the `plan` command's output).
pub struct PlanFile<'a>(pub &'a std::path::Path);

impl Outputs for PlanFile<'_> {
    fn plan(&mut self, plan: &Plan) -> Result<(), WriteError> {
        crate::io::save_json(self.0, plan)
    }
    fn report(&mut self, _: &Report) -> Result<(), WriteError> {
        Ok(())
    }
}

/// Writes the plan and the report into a folder as plan.json and report.json (`run`'s
/// staging folder).
pub struct RunFiles<'a>(pub &'a std::path::Path);

impl Outputs for RunFiles<'_> {
    fn plan(&mut self, plan: &Plan) -> Result<(), WriteError> {
        crate::io::save_json(&self.0.join("plan.json"), plan)
    }
    fn report(&mut self, report: &Report) -> Result<(), WriteError> {
        crate::io::save_json(&self.0.join("report.json"), report)
    }
}
