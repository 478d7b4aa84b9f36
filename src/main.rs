//! `covert-twin`: the command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use covert_twin::pipeline::{self, Fly, Pipeline, PipelineError, PlanFile, RunFiles};
use covert_twin::plan::{Plan, Scheme};
use covert_twin::progress::{self, Progress};
use covert_twin::settings::{BlockForm, PowerForm, SolverSettings};
use covert_twin::summary::SceneSummary;
use covert_twin::twin::{self, flight::Flight, Report};
use covert_twin::verify;
use covert_twin::Scene;
use covert_twin::{say, tell};

#[derive(Parser)]
#[command(
    name = "covert-twin",
    version,
    about = "Covert THz communication via a UAV-mounted IRS: plan, fly, evaluate, record"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Say a planning failure whole, with the conic solver's status (by default in the
    /// user's terms; a plan's history keeps the whole message either way).
    #[arg(long, global = true)]
    verbose: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scene and print its derived quantities.
    Check {
        scene: PathBuf,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Optimise a plan with the paper's BSCA (Algorithm 4).
    Plan {
        scene: PathBuf,
        #[arg(long, value_enum, default_value = "jtcd")]
        scheme: Scheme,
        /// Where to write the plan (JSON).
        #[arg(long, default_value = "plan.json")]
        out: PathBuf,
        #[command(flatten)]
        planner: PlannerArgs,
    },
    /// Fly a plan in the twin and evaluate its links and the Willies' radiometers.
    Simulate {
        scene: PathBuf,
        plan: PathBuf,
        /// Where to write the report (JSON).
        #[arg(long, default_value = "report.json")]
        out: PathBuf,
        /// Also write a Rerun recording here.
        #[arg(long)]
        rrd: Option<PathBuf>,
        #[command(flatten)]
        twin: TwinArgs,
    },
    /// Plan, simulate and record: writes plan.json, report.json and recording.rrd in DIR.
    Run {
        scene: PathBuf,
        #[arg(long, value_enum, default_value = "jtcd")]
        scheme: Scheme,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        #[command(flatten)]
        planner: PlannerArgs,
        #[command(flatten)]
        twin: TwinArgs,
    },
    /// Read a Rerun recording back and list its entities and timelines.
    Inspect {
        rrd: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// Plan (and fly) every point of a sweep: `sweep SWEEP.toml --out DIR`, or join shard
    /// folders with `sweep merge DIR... --out DIR`.
    Sweep(SweepArgs),
    /// Recompute every constraint and the objective of a plan; exit 1 if any is violated.
    Verify {
        scene: PathBuf,
        plan: PathBuf,
        /// Print the verification as JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct SweepArgs {
    #[command(subcommand)]
    merge: Option<SweepCommand>,
    /// The sweep file (TOML): base scene, schemes, action and axes.
    #[arg(required = true)]
    file: Option<PathBuf>,
    /// Output folder (`points/`, `results.csv`, `timings.csv`, `sweep.json`).
    #[arg(long, required = true)]
    out: Option<PathBuf>,
    /// Run only every N-th point from I (`I/N`), e.g. one task of a Slurm array.
    #[arg(long)]
    shard: Option<covert_twin::sweep::Shard>,
    /// Points planned at once (default: the machine's cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Use the file's `[quick.axes]` (fewer points).
    #[arg(long)]
    quick: bool,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Join the outputs of a sweep's shards into one folder, as the one-machine run writes it.
    Merge {
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        #[arg(long)]
        out: PathBuf,
    },
}

/// Overrides of the scene's `[solver]` that `plan` and `run` share.
#[derive(clap::Args)]
struct PlannerArgs {
    /// Override `solver.power_form`.
    #[arg(long, value_enum)]
    power_form: Option<PowerForm>,
    /// Override `solver.blocks`: `joint` trajectory–power blocks or the paper's.
    #[arg(long, value_enum)]
    blocks: Option<BlockForm>,
    /// Override `solver.starts`: initial points planned from in parallel.
    #[arg(long)]
    starts: Option<usize>,
    /// Override `solver.covertness`: the L² `bound` on the IRS leakage or the `exact` array
    /// factor toward each Willie.
    #[arg(long, value_enum)]
    covertness: Option<covert_twin::settings::Covertness>,
    /// Override `solver.beam`: `aligned` phases in closed form, or `sdr` (Algorithm 1).
    #[arg(long, value_enum)]
    beam: Option<covert_twin::settings::Beam>,
    /// Override `solver.schedule_power`: scheduling and power as `separate` blocks (P1.1,
    /// P2) or one `joint` block (Appendix A).
    #[arg(long, value_enum)]
    schedule_power: Option<covert_twin::settings::SchedulePower>,
    /// Override `solver.position_margin_m`: the UAV position error (m) covertness is planned
    /// against beyond the flight's own deviation.
    #[arg(long)]
    position_margin: Option<f64>,
    /// Override `solver.covert_over`: covert over each slot's motion through its mean gains
    /// (`slot_mean`, the default) or at every instant's worst (`slot`), or at the `waypoint`s
    /// only (the paper's; not safe in flight).
    #[arg(long, value_enum)]
    covert_over: Option<covert_twin::settings::CovertOver>,
    /// Override `solver.objective_over`: each slot's rate and power counted at the `waypoint`
    /// and the slot's velocity (the paper's, the default), or as their means over the slot's
    /// window with the phases held (`slot_mean`, as the twin flies them).
    #[arg(long, value_enum)]
    objective_over: Option<covert_twin::settings::ObjectiveOver>,
    /// Run every start to its end: turn off `solver.race`, which stops, after each outer
    /// iteration, the starts far below the leader.
    #[arg(long)]
    no_race: bool,
    /// Plan on the mission's grid only: turn off `solver.coarse_slots`, which plans a long
    /// mission first on coarser grids.
    #[arg(long)]
    no_coarse: bool,
}

impl PlannerArgs {
    fn apply(&self, solver: &mut SolverSettings) -> Result<(), String> {
        if let Some(form) = self.power_form {
            solver.power_form = form;
        }
        if let Some(blocks) = self.blocks {
            solver.blocks = blocks;
        }
        if let Some(c) = self.covertness {
            solver.covertness = c;
        }
        if let Some(b) = self.beam {
            solver.beam = b;
        }
        if let Some(sp) = self.schedule_power {
            solver.schedule_power = sp;
        }
        if let Some(r) = self.position_margin {
            solver.position_margin_m = r;
        }
        if let Some(c) = self.covert_over {
            solver.covert_over = c;
        }
        if let Some(r) = self.objective_over {
            solver.objective_over = r;
        }
        if let Some(n) = self.starts {
            solver.starts = n;
        }
        if self.no_race {
            solver.race = false;
        }
        if self.no_coarse {
            solver.coarse_slots = 0;
        }
        // The one check of the settings; an override out of range is named as given.
        solver.validate().map_err(|e| match e.field {
            "position_margin_m" if self.position_margin.is_some() => format!("--position-margin {}", e.problem),
            "starts" if self.starts.is_some() => format!("--starts {}", e.problem),
            _ => e.to_string(),
        })
    }
}

/// What `simulate` and `run` share.
#[derive(clap::Args)]
struct TwinArgs {
    /// Monte-Carlo trials per hypothesis, per Willie, per slot (default: the scene's).
    #[arg(long)]
    trials: Option<usize>,
    /// Seed of every random draw (default: the scene's).
    #[arg(long)]
    seed: Option<u64>,
    /// Also stream the recording to a Rerun viewer (spawned if none is running).
    #[arg(long)]
    spawn: bool,
    /// Fly a plan that fails `verify` instead of refusing it; the report lists its
    /// violations and the summary says so first.
    #[arg(long)]
    allow_violations: bool,
    /// Fly in closed loop: re-plan the rest of the mission from the UAVs' state every
    /// EVERY_S seconds of simulated time, and whenever a UAV strays --replan-tracking from
    /// its reference (default: the scene's `simulation.replan_every_s`, which is 3 s where
    /// its wind has gusts; open loop without).
    #[arg(long, value_name = "EVERY_S")]
    replan: Option<f64>,
    /// Fly the plan as given, open loop, whatever the scene's closed loop.
    #[arg(long, conflicts_with_all = ["replan", "replan_tracking"])]
    open_loop: bool,
    /// The tracking error that triggers a re-plan, m (default: the scene's
    /// `simulation.replan_tracking_m`).
    #[arg(long, value_name = "M")]
    replan_tracking: Option<f64>,
}

impl TwinArgs {
    /// The twin's options, the closed loop's checked against the scene's.
    fn options(&self, scene: &Scene) -> Result<twin::Options, String> {
        let positive = |flag: &str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(x)
            } else {
                Err(format!(
                    "{flag}: must be a positive number of {}, got {x}",
                    if flag == "--replan" { "seconds" } else { "metres" }
                ))
            }
        };
        let sim = &scene.simulation;
        let every_s = self.replan.map(|x| positive("--replan", x)).transpose()?.or(sim.replan_every_s);
        let tracking_m = self.replan_tracking.map(|x| positive("--replan-tracking", x)).transpose()?;
        if tracking_m.is_some() && every_s.is_none() {
            return Err("--replan-tracking: needs --replan (or the scene's simulation.replan_every_s)".into());
        }
        let replan = every_s.map(|every_s| covert_twin::scene::Replanning {
            every_s,
            tracking_m: tracking_m.unwrap_or(sim.replan_tracking_m),
        });
        Ok(twin::Options {
            trials: self.trials,
            seed: self.seed,
            allow_violations: self.allow_violations,
            replan,
            open_loop: self.open_loop,
            ..twin::Options::default()
        })
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    progress::set_verbose(cli.verbose);
    // On SIGINT/SIGTERM, remove the temporary files and staging folder being written.
    covert_twin::io::clean_up_on_signals();
    let outcome = run(cli);
    // An error that an interruption caused (its clean-up removed a file being written) is
    // not the user's: the clean-up thread reports and exits.
    covert_twin::io::wait_if_interrupted();
    match outcome {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(message) => {
            tell!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn load_scene(path: &Path) -> Result<(Scene, SolverSettings), String> {
    Scene::load(path).map_err(|e| e.to_string())
}

fn load_plan(path: &Path) -> Result<Plan, String> {
    // A plan holds at most MAX_PLAN_PHASES phases, ~20 bytes each in JSON.
    let limit = (covert_twin::scene::MAX_PLAN_PHASES as u64) * 24 + (64 << 20);
    let text =
        covert_twin::io::read_limited(path, limit).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    Plan::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))
}

fn run(cli: Cli) -> Result<bool, String> {
    match cli.command {
        Command::Check { scene, json } => {
            let (scene, solver) = load_scene(&scene)?;
            let summary = SceneSummary::of(&scene, &solver);
            if json {
                say!("{}", serde_json::to_string(&summary).map_err(|e| e.to_string())?);
            } else {
                covert_twin::io::write_std(covert_twin::io::Std::Out, format_args!("{}", summary.to_text()));
            }
            Ok(true)
        }
        Command::Plan { scene, scheme, out, planner } => {
            let (scene, mut solver) = load_scene(&scene)?;
            planner.apply(&mut solver)?;
            covert_twin::io::check_writable(&out).map_err(|e| format!("--out {}: {e}", out.display()))?;
            let mut progress = Progress::new();
            let run = Pipeline { scene: &scene, solver: &solver, scheme, fly: Fly::No }
                .run(&mut [&mut progress], &|_, _| {}, &mut PlanFile(&out))
                .map_err(|e| pipeline_error(&scene, e))?;
            let (plan, v) = (&run.plan, &run.verification);
            say!(
                "{}: mAEE {:.2} bits/J, mACT {:.4} Mb/s, APC {:.2} W after {} iterations{} in {:.2} s; verify: {}; wrote {}",
                scheme.name(),
                plan.metrics.maee,
                plan.metrics.mact_bps / 1e6,
                plan.metrics.apc_w,
                plan.history.len().saturating_sub(1),
                plan.coarse_text(),
                plan.wall_s,
                if v.passed { "passed" } else { "FAILED" },
                out.display()
            );
            if let Some(note) = pipeline::margin_note(&scene, &solver) {
                say!("note: {note}");
            }
            if let Some(note) = pipeline::zero_note(&scene, plan) {
                say!("WARNING: {note}");
            }
            Ok(v.passed)
        }
        Command::Simulate { scene, plan, out, rrd, twin } => {
            let (scene, _) = load_scene(&scene)?;
            let options = twin.options(&scene)?;
            let plan_value = load_plan(&plan)?;
            // Every output is checked before the twin flies.
            for path in std::iter::once(&out).chain(&rrd) {
                covert_twin::io::check_writable(path).map_err(|e| format!("{}: {e}", path.display()))?;
            }
            let (report, flight) = simulate(&scene, &plan_value, options, &plan)?;
            covert_twin::io::write_json(&out, &report).map_err(|e| format!("{}: {e}", out.display()))?;
            covert_twin::io::write_std(covert_twin::io::Std::Out, format_args!("{}", report.to_text()));
            say!("wrote {}", out.display());
            if let Some(path) = rrd {
                record(Some((&path, &path)), &scene, &plan_value, &flight, &report)?;
            }
            if twin.spawn {
                record(None, &scene, &plan_value, &flight, &report)?;
            }
            Ok(true)
        }
        Command::Inspect { rrd, json } => inspect(&rrd, json),
        Command::Run { scene, scheme, out, planner, twin } => {
            let (scene, mut solver) = load_scene(&scene)?;
            planner.apply(&mut solver)?;
            let options = twin.options(&scene)?;
            // The three outputs are built in a staging folder beside `out` and swapped in
            // together; a folder that cannot be written fails here, before any planning.
            let staged = covert_twin::io::Staged::begin(&out).map_err(|e| format!("--out {}: {e}", out.display()))?;
            // Whatever fails, the old set stays as it was and no staging folder is left.
            let published = match run_into(&scene, &solver, scheme, &staged, options, twin.spawn) {
                Ok(passed) => staged
                    .publish()
                    .map(|_| passed)
                    .map_err(|e| format!("{}: cannot publish the outputs: {e}", out.display())),
                Err(e) => {
                    staged.abandon();
                    Err(e)
                }
            };
            let passed = published?;
            say!(
                "published {}/plan.json, report.json{}",
                out.display(),
                if cfg!(feature = "record") { " and recording.rrd" } else { "" }
            );
            Ok(passed)
        }
        Command::Sweep(args) => sweep(args),
        Command::Verify { scene, plan, json } => {
            let (scene, _) = load_scene(&scene)?;
            let plan_value = load_plan(&plan)?;
            verify::fits(&scene, &plan_value)
                .map_err(|e| format!("{} does not belong to {}: {e}", plan.display(), scene.source.display()))?;
            let v = verify::verify(&scene, &plan_value);
            if json {
                say!("{}", serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?);
            } else {
                covert_twin::io::write_std(covert_twin::io::Std::Out, format_args!("{}", v.to_text()));
            }
            Ok(v.passed)
        }
    }
}

fn sweep(args: SweepArgs) -> Result<bool, String> {
    use covert_twin::sweep;
    let (results, out) = match args.merge {
        Some(SweepCommand::Merge { dirs, out }) => (sweep::merge(&dirs, &out).map_err(|e| e.to_string())?, out),
        None => {
            let (Some(file), Some(out)) = (args.file, args.out) else {
                return Err("sweep: give SWEEP.toml and --out DIR".into());
            };
            let s = sweep::Sweep::load(&file, args.quick).map_err(|e| e.to_string())?;
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let total = s.points().iter().filter(|p| sweep::Shard::covers(args.shard, p.index)).count();
            // Never more threads than points or cores (regression: --jobs 100000 on 6 points hung).
            let jobs = match args.jobs {
                Some(0) => return Err("--jobs: give at least 1".into()),
                Some(j) => j.min(total.max(1)).min(cores),
                None => cores,
            };
            let bar = progress::bar(total as u64, "sweep: point {pos}/{len} {bar:30} eta {eta}");
            let progress = |p: sweep::Progress<'_>| match &bar {
                Some(b) => {
                    b.set_position(p.done as u64);
                    b.println(p.result.to_line());
                }
                None => tell!(
                    "[{}/{}] {}{}",
                    p.done,
                    p.total,
                    p.result.to_line(),
                    if p.resumed { " (resumed)" } else { "" }
                ),
            };
            let results = sweep::run(&s, &out, args.shard, jobs, &progress).map_err(|e| e.to_string())?;
            progress::finish(&bar);
            (results, out)
        }
    };
    let rows: usize = results.iter().map(|r| r.rows.len()).sum();
    let errors: usize = results.iter().flat_map(|r| &r.rows).filter(|row| row.error.is_some()).count();
    say!("{} points, {rows} rows ({errors} errors): wrote {}", results.len(), out.join("results.csv").display());
    Ok(true)
}

/// `run`'s work, its outputs written into the staging folder.
#[allow(clippy::too_many_arguments)]
fn run_into(
    scene: &Scene,
    solver: &SolverSettings,
    scheme: Scheme,
    staged: &covert_twin::io::Staged,
    options: twin::Options,
    spawn: bool,
) -> Result<bool, String> {
    let mut progress = Progress::new();
    let bar = progress::bar(scene.slots as u64, "twin: slot {pos}/{len} {bar:30}");
    let t0 = std::time::Instant::now();
    let run = Pipeline { scene, solver, scheme, fly: Fly::Always(options) }.run(
        &mut [&mut progress],
        &progress::ticker(&bar),
        &mut RunFiles(&staged.staging),
    );
    progress::finish(&bar);
    let run = run.map_err(|e| pipeline_error(scene, e))?;
    let (plan, v) = (&run.plan, &run.verification);
    let (report, flight) = run
        .flown
        .expect("`run` flies every plan")
        .map_err(|e| format!("{}: {e}", staged.path("plan.json").display()))?;
    tell!("planned and simulated {} slots in {:.2} s", scene.slots, t0.elapsed().as_secs_f64());
    say!(
        "plan: {} iterations{} in {:.2} s, verify {}",
        plan.history.len().saturating_sub(1),
        plan.coarse_text(),
        plan.wall_s,
        if v.passed { "passed" } else { "FAILED" }
    );
    if let Some(note) = pipeline::zero_note(scene, plan) {
        say!("WARNING: {note}");
    }
    covert_twin::io::write_std(covert_twin::io::Std::Out, format_args!("{}", report.to_text()));
    if cfg!(feature = "record") {
        record(
            Some((&staged.path("recording.rrd"), &staged.target.join("recording.rrd"))),
            scene,
            plan,
            &flight,
            &report,
        )?;
    } else {
        say!("(built without the `record` feature: no recording)");
    }
    if spawn {
        record(None, scene, plan, &flight, &report)?;
    }
    Ok(v.passed)
}

/// A pipeline error as the command line says it: a planning failure names the scene file.
fn pipeline_error(scene: &Scene, e: PipelineError) -> String {
    match e {
        PipelineError::Plan(e) => format!("{}: {}", scene.source.display(), progress::failure(&e)),
        PipelineError::Output(e) => e.to_string(),
    }
}

fn simulate(scene: &Scene, plan: &Plan, options: twin::Options, path: &Path) -> Result<(Report, Flight), String> {
    let start = std::time::Instant::now();
    // A bar on a terminal: with many trials the radiometers take long.
    let bar = progress::bar(scene.slots as u64, "twin: slot {pos}/{len} {bar:30}");
    let out = twin::simulate_with_progress(scene, plan, options, &progress::ticker(&bar))
        .map_err(|e| format!("{}: {e}", path.display()));
    progress::finish(&bar);
    let out = out?;
    tell!("simulated {} slots in {:.2} s", scene.slots, start.elapsed().as_secs_f64());
    Ok(out)
}

/// Records to a file (`Some((written, shown))`: written at one path, named in the message by
/// the path it will have, e.g. after `run` publishes its staging folder) or a spawned viewer.
#[cfg(feature = "record")]
fn record(
    path: Option<(&Path, &Path)>,
    scene: &Scene,
    plan: &Plan,
    flight: &Flight,
    report: &Report,
) -> Result<(), String> {
    use covert_twin::record::{self, Sink};
    let start = std::time::Instant::now();
    let sink = path.map_or(Sink::Spawn, |(p, _)| Sink::File(p));
    record::record(sink, scene, plan, flight, report).map_err(|e| e.to_string())?;
    match path {
        Some((_, shown)) => say!(
            "wrote {} in {:.2} s (open it with `rerun {}`)",
            shown.display(),
            start.elapsed().as_secs_f64(),
            shown.display()
        ),
        None => say!("streamed the recording to a Rerun viewer"),
    }
    Ok(())
}

#[cfg(not(feature = "record"))]
fn record(_: Option<(&Path, &Path)>, _: &Scene, _: &Plan, _: &Flight, _: &Report) -> Result<(), String> {
    Err("this build has no Rerun recording: rebuild with the default `record` feature".into())
}

#[cfg(feature = "record")]
fn inspect(path: &Path, json: bool) -> Result<bool, String> {
    // A damaged file can make rerun's Arrow decoder panic; `inspect` catches that and names the
    // byte, so the default hook's report of the panic would only mislead.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let read = covert_twin::record::inspect(path);
    std::panic::set_hook(hook);
    let c = read.map_err(|e| e.to_string())?;
    if json {
        say!("{}", serde_json::to_string_pretty(&c).map_err(|e| e.to_string())?);
    } else {
        covert_twin::io::write_std(covert_twin::io::Std::Out, format_args!("{}: {}", path.display(), c.to_text()));
    }
    Ok(true)
}

#[cfg(not(feature = "record"))]
fn inspect(_: &Path, _: bool) -> Result<bool, String> {
    Err("this build has no Rerun support: rebuild with the default `record` feature".into())
}
