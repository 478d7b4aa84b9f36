//! Wall time of each planner subproblem on a scene, of whole plans (the paper's blocks from
//! one start, the joint blocks from one start, the defaults), beside clarabel's own solve time
//! (the floor) so the modelling overhead shows; with `--scaling`, the planner's wall against
//! K, L and N.
//!
//!     cargo run --release --example bench_planner -- scenes/paper.toml [repeats] [--scaling]

use std::path::{Path, PathBuf};
use std::time::Instant;

use covert_twin::plan::{Plan, Scheme};
use covert_twin::planner;
use covert_twin::planner::blocks::{power, schedule, schedule_power, trajectory};
use covert_twin::planner::starts::circles;
use covert_twin::scene::Craft;
use covert_twin::settings::{BlockForm, SolverSettings};
use covert_twin::Scene;

fn time<T>(repeats: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut out = f();
    let start = Instant::now();
    for _ in 1..repeats {
        out = f();
    }
    let total = if repeats > 1 { start.elapsed().as_secs_f64() / (repeats - 1) as f64 } else { f64::NAN };
    (total, out)
}

/// Wall, clarabel, solves and IPM iterations of a plan, summed over every start.
fn totals(p: &Plan) -> (f64, usize, u64) {
    let solver = p.starts.iter().map(|s| s.solver_s).sum();
    let solves = p.starts.iter().map(|s| s.conic_solves).sum();
    let ipm = p.starts.iter().map(|s| s.ipm_iterations).sum();
    (solver, solves, ipm)
}

fn plan_row(
    name: &str,
    scene: &Scene,
    solver: &SolverSettings,
    scheme: Scheme,
) -> Result<(), Box<dyn std::error::Error>> {
    let p = planner::plan(scene, solver, scheme, &mut [])?;
    let (clarabel_s, solves, ipm) = totals(&p);
    println!(
        "| {name} | {} | {:.2} | {:.2} | {:.0} % | {solves} | {ipm} | {:.1} |",
        scheme.name(),
        p.wall_s,
        clarabel_s,
        100.0 * clarabel_s / p.wall_s.max(1e-9) / rayon::current_num_threads().min(p.starts.len()) as f64,
        p.metrics.maee
    );
    Ok(())
}

fn variant(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "the scene has no `{from}`");
    text.replace(from, to)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scaling = args.iter().any(|a| a == "--scaling");
    let mut rest = args.iter().filter(|a| !a.starts_with("--"));
    let path = PathBuf::from(rest.next().cloned().unwrap_or_else(|| "scenes/paper.toml".into()));
    let repeats: usize = rest.next().map(|r| r.parse()).transpose()?.unwrap_or(5).max(2);
    let (scene, solver) = Scene::load(&path)?;
    println!(
        "scene {} (N = {}, K = {}), {} threads, {} timed repeats after one warm-up\n",
        scene.name,
        scene.slots,
        scene.ues.len(),
        rayon::current_num_threads(),
        repeats - 1
    );
    println!("| subproblem | wall ms | clarabel ms | IPM iterations | variables | rows | cones |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    let (t, start) = time(repeats, || circles::initial_slots(&scene, &solver).expect("initial point"));
    println!("| IFTR initial point | {:.2} | – | – | – | – | – |", t * 1e3);
    let (t, points) =
        time(repeats, || planner::starts::initial_points(&scene, &solver, solver.starts).expect("starts"));
    println!("| {} starts (tours: best positions, tracking) | {:.2} | – | – | – | – | – |", points.len(), t * 1e3);
    let (t, (sched, out)) = time(repeats, || schedule::optimise(&scene, &solver, &start).expect("P1"));
    println!(
        "| P1.1 scheduling (whole PSCA, {} LPs) | {:.2} | {:.2} | {} | – | – | – |",
        out.solves,
        t * 1e3,
        out.solver_s * 1e3,
        out.ipm_iterations
    );
    let (t, (powered, out)) = time(repeats, || power::optimise(&scene, &solver, &sched).expect("P2"));
    println!(
        "| P2 power (exact, one solve) | {:.2} | {:.2} | {} | – | – | – |",
        t * 1e3,
        out.solver_s * 1e3,
        out.ipm_iterations
    );
    // Appendix A's block takes tens of SCA solves: timed once, without a warm-up.
    let t0 = Instant::now();
    let (_, out) = schedule_power::optimise(&scene, &solver, &start).expect("P̃3.1");
    let t = t0.elapsed().as_secs_f64();
    println!(
        "| (P̃3.1) joint scheduling–power (whole block, {} SCA solves, one run; per solve {:.0} ms) | {:.2} | {:.2} | {} | – | – | – |",
        out.solves,
        t * 1e3 / out.solves.max(1) as f64,
        t * 1e3,
        out.solver_s * 1e3,
        out.ipm_iterations
    );
    for form in [BlockForm::Paper, BlockForm::Joint] {
        let s = SolverSettings { blocks: form, ..solver };
        for (name, craft) in [("UCJ", Craft::Ucj), ("UIRS", Craft::Uirs)] {
            let label = format!("{name} step, {form:?} block (one SCA solve)");
            match time(repeats, || trajectory::sca_step(&scene, &s, &powered, craft, s.trust.initial_m)) {
                (t, Ok((_, st))) => println!(
                    "| {label} | {:.2} | {:.2} | {} | {} | {} | {} |",
                    t * 1e3,
                    st.solver_s * 1e3,
                    st.iterations,
                    st.variables,
                    st.rows,
                    st.cones
                ),
                (t, Err(e)) => println!("| {label} | {:.2} | failed: {e} | | | | |", t * 1e3),
            }
        }
    }

    println!();
    println!("Whole plans (clarabel share = clarabel time / (wall × threads in use)):\n");
    println!(
        "| planner | scheme | wall s | clarabel s | clarabel share | conic solves | IPM iterations | mAEE bits/J |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|");
    let paper1 = SolverSettings { blocks: BlockForm::Paper, starts: 1, ..solver };
    let joint1 = SolverSettings { starts: 1, ..solver };
    for (name, s) in
        [("--blocks paper --starts 1", &paper1), ("--blocks joint --starts 1", &joint1), ("defaults", &solver)]
    {
        for scheme in [Scheme::Cd, Scheme::Td, Scheme::Jtcd] {
            plan_row(name, &scene, s, scheme)?;
        }
    }

    if scaling {
        println!();
        println!("Scaling, `--blocks paper --starts 1`, JTCD (from {}):\n", path.display());
        println!("| K | L | N | wall s | clarabel s | conic solves | IPM iterations | mAEE bits/J |");
        println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
        let text = std::fs::read_to_string(&path)?;
        let ues = |k: usize| format!("count = {k}\ninner_radius_m = 100.0\nouter_radius_m = 200.0\nseed = 3\n");
        let positions =
            text.find("positions_m").and_then(|a| text[a..].find("\n]").map(|b| text[a..a + b + 2].to_string()));
        let Some(positions) = positions else {
            println!("(the scene gives no `positions_m` list to replace)");
            return Ok(());
        };
        for (k, lx, ly, duration) in
            [(5, 5, 6, 30.0), (3, 5, 6, 30.0), (8, 5, 6, 30.0), (5, 10, 10, 30.0), (5, 5, 6, 15.0), (8, 10, 10, 30.0)]
        {
            let t = variant(&text, &positions, &ues(k));
            let t = variant(&t, "lx = 5\n", &format!("lx = {lx}\n"));
            let t = variant(&t, "ly = 6\n", &format!("ly = {ly}\n"));
            let t = variant(&t, "duration_s = 30.0", &format!("duration_s = {duration:.1}"));
            let (s, solver) = Scene::from_toml_str(&t, Path::new("scaling.toml"))?;
            let solver = SolverSettings { blocks: BlockForm::Paper, starts: 1, ..solver };
            match planner::plan(&s, &solver, Scheme::Jtcd, &mut []) {
                Ok(p) => {
                    let (clarabel_s, solves, ipm) = totals(&p);
                    println!(
                        "| {k} | {} | {} | {:.2} | {:.2} | {solves} | {ipm} | {:.1} |",
                        lx * ly,
                        s.slots,
                        p.wall_s,
                        clarabel_s,
                        p.metrics.maee
                    );
                }
                Err(e) => println!("| {k} | {} | {} | failed: {e} | | | | |", lx * ly, s.slots),
            }
        }
    }
    Ok(())
}
