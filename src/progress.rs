//! Progress of the planner on stderr, as an [`Observer`] of the BSCA loop: a spinner per start
//! on a terminal (several starts run at once), plain lines otherwise.

use std::io::IsTerminal;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

use crate::plan::{StartRun, Termination};
use crate::planner::{Event, Observer, PlanError};

/// A bar of `len` steps on a terminal (`template` after the spinner and the elapsed time),
/// nothing elsewhere.
pub fn bar(len: u64, template: &str) -> Option<ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let b = ProgressBar::new(len);
        b.set_style(
            ProgressStyle::with_template(&format!("{{spinner}} [{{elapsed}}] {template}"))
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    })
}

/// A progress callback `(done, total)` that moves `bar`.
pub fn ticker(bar: &Option<ProgressBar>) -> impl Fn(usize, usize) + Sync + '_ {
    move |done, _| {
        if let Some(b) = bar {
            b.set_position(done as u64);
        }
    }
}

/// Clears `bar` from the terminal.
pub fn finish(bar: &Option<ProgressBar>) {
    if let Some(b) = bar {
        b.finish_and_clear();
    }
}

/// The planner's progress display.
pub struct Progress {
    multi: Option<MultiProgress>,
    bars: std::collections::BTreeMap<usize, ProgressBar>,
    /// What each start is doing, for the heartbeat (plain lines only: a terminal's spinners
    /// tick by themselves).
    doing: Arc<Mutex<Doing>>,
    heartbeat: Option<std::thread::JoinHandle<()>>,
}

/// Longest quiet spell of the plain lines, s: a long block says where it is in between.
pub const HEARTBEAT_S: f64 = 10.0;

/// What the heartbeat knows: when the last line was said, and each start's current work.
#[derive(Default)]
struct Doing {
    said: Option<Instant>,
    began: Option<Instant>,
    work: std::collections::BTreeMap<usize, (String, Instant)>,
    over: bool,
}

impl Doing {
    /// The heartbeat's line where nothing was said for HEARTBEAT_S.
    fn due(&mut self, now: Instant) -> Option<String> {
        let said = self.said?;
        if self.over || now.duration_since(said).as_secs_f64() < HEARTBEAT_S {
            return None;
        }
        self.said = Some(now);
        let total = self.began.map_or(0.0, |b| now.duration_since(b).as_secs_f64());
        let work: Vec<String> = self
            .work
            .iter()
            .map(|(s, (what, since))| {
                format!("[start {s}] {what} for {:.0} s", now.duration_since(*since).as_secs_f64())
            })
            .collect();
        Some(if work.is_empty() {
            format!("still preparing the initial points ({total:.0} s)")
        } else {
            format!("still planning ({total:.0} s): {}", work.join("; "))
        })
    }
}

impl Default for Progress {
    fn default() -> Progress {
        Progress::new()
    }
}

impl Progress {
    pub fn new() -> Progress {
        let multi = std::io::stderr().is_terminal().then(MultiProgress::new);
        let doing = Arc::new(Mutex::new(Doing::default()));
        let heartbeat = multi.is_none().then(|| {
            let doing = Arc::clone(&doing);
            std::thread::spawn(move || loop {
                std::thread::park_timeout(std::time::Duration::from_millis(250));
                let mut d = doing.lock().unwrap_or_else(|p| p.into_inner());
                if d.over {
                    return;
                }
                if let Some(line) = d.due(Instant::now()) {
                    drop(d);
                    emit(format_args!("{line}"));
                }
            })
        });
        Progress { multi, bars: Default::default(), doing, heartbeat }
    }

    fn doing(&self) -> std::sync::MutexGuard<'_, Doing> {
        self.doing.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn say(&mut self, start: usize, line: String) {
        self.doing().said = Some(Instant::now());
        match (&self.multi, self.bars.get(&start)) {
            (Some(_), Some(b)) => b.set_message(line),
            _ => emit(format_args!("[start {start}] {line}")),
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.doing().over = true;
        if let Some(h) = self.heartbeat.take() {
            h.thread().unpark();
            let _ = h.join();
        }
    }
}

/// `--verbose`: failures are said whole, with the conic solver's own words.
static VERBOSE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Sets how the command line says a failure, once at start.
pub fn set_verbose(on: bool) {
    VERBOSE.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// A planning failure as a line says it: in the user's terms ([`PlanError::plain`]), or
/// whole with `--verbose`.
pub fn failure(e: &PlanError) -> String {
    if VERBOSE.load(std::sync::atomic::Ordering::Relaxed) {
        e.to_string()
    } else {
        e.plain()
    }
}

/// One line on stderr ([`crate::io::write_std`]: a closed stderr ends the program quietly).
fn emit(args: std::fmt::Arguments<'_>) {
    crate::io::write_std(crate::io::Std::Err, format_args!("{args}\n"));
}

/// A start's label as a line shows it: a tour of many UEs by its first and last few.
fn shown(label: &str) -> String {
    const MOST: usize = 100;
    if label.chars().count() <= MOST {
        return label.to_string();
    }
    let head: String = label.chars().take(MOST / 2).collect();
    let tail: String = label.chars().rev().take(MOST / 2).collect::<Vec<_>>().into_iter().rev().collect();
    format!("{head}…{tail}")
}

impl Observer for Progress {
    fn observe(&mut self, event: &Event<'_>) {
        match event {
            Event::Preparing { starts, ues, slots } => {
                let mut d = self.doing();
                (d.said, d.began) = (Some(Instant::now()), Some(Instant::now()));
                drop(d);
                emit(format_args!(
                    "planning: {ues} UEs over {slots} slots; preparing {starts} initial point{}",
                    if *starts == 1 { "" } else { "s" }
                ));
            }
            Event::Start { start, starts, label, scheme, initial } => {
                if let Some(m) = &self.multi {
                    let b = m.add(ProgressBar::new_spinner());
                    b.set_style(
                        ProgressStyle::with_template("{spinner} [{elapsed}] {prefix} {msg}")
                            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
                    );
                    b.set_prefix(format!("start {}/{starts} ({}):", start + 1, shown(label)));
                    b.enable_steady_tick(std::time::Duration::from_millis(120));
                    self.bars.insert(*start, b);
                }
                self.say(
                    *start,
                    format!("{}: {}, initial mAEE {:.2} bits/J", scheme.name(), shown(label), initial.maee),
                );
            }
            Event::BlockBegin { start, iteration, block } => {
                self.doing().work.insert(*start, (format!("{block} of iteration {iteration}"), Instant::now()));
            }
            Event::BlockDone { start, iteration, run } => self.say(
                *start,
                format!(
                    "iteration {iteration}: {} {} in {:.2} s{}, mAEE {:.2} bits/J",
                    run.block,
                    match (run.accepted, run.termination) {
                        (false, _) => "rejected",
                        (true, Termination::NoProgress) => "made no move",
                        (true, _) => "kept",
                    },
                    run.wall_s,
                    if run.sca_steps == 0 { String::new() } else { format!(" ({} SCA steps)", run.sca_steps) },
                    run.maee
                ),
            ),
            Event::IterationDone { start, iteration: it } => self.say(
                *start,
                format!(
                    "iteration {} done: mAEE {:.2} bits/J, mACT {:.4} Mb/s, APC {:.2} W",
                    it.iteration,
                    it.maee,
                    it.mact_bps / 1e6,
                    it.apc_w
                ),
            ),
            Event::StartDone { start, result, error } => {
                self.doing().work.remove(start);
                let line = start_done(result, *error);
                match self.bars.remove(start) {
                    Some(b) => b.finish_with_message(line),
                    None => {
                        self.doing().said = Some(Instant::now());
                        emit(format_args!("[start {start}] {line}"))
                    }
                }
            }
            Event::Finished(p) => {
                self.doing().over = true;
                if let Some(m) = &self.multi {
                    let _ = m.clear();
                }
                emit(format_args!(
                    "best start: {} ({}), mAEE {:.2} bits/J",
                    p.start,
                    shown(&p.starts[p.start].label),
                    p.metrics.maee
                ));
            }
        }
    }
}

/// The line that ends a start, the reason in the user's terms: the solver's words stay in
/// the plan's history (`result.error`).
fn start_done(result: &StartRun, error: Option<&PlanError>) -> String {
    let error = error.map(failure);
    match (&result.maee, &error) {
        (Some(v), _) if result.raced_out.is_some() => {
            format!(
                "stopped by the race: mAEE {v:.2} bits/J after {} iterations in {:.2} s, far below the leader",
                result.outer_iterations, result.wall_s
            )
        }
        (Some(v), Some(e)) => format!(
            "ended by a failure in iteration {}: {e}; it keeps the plan it had, mAEE {v:.2} bits/J, in {:.2} s",
            result.outer_iterations, result.wall_s
        ),
        (Some(v), None) => {
            format!("done: mAEE {v:.2} bits/J after {} iterations in {:.2} s", result.outer_iterations, result.wall_s)
        }
        (None, e) => format!("failed: {}", e.clone().unwrap_or_default()),
    }
}

#[cfg(test)]
mod tests {
    use std::time::Instant;

    use crate::conic::ConicError;
    use crate::plan::{BlockKind, StartRun};
    use crate::planner::error::BlockProblem;
    use crate::planner::PlanError;
    use crate::progress::{start_done, Doing};
    use crate::scene::Craft;

    /// Issue 35: plans of 200 UEs said nothing for 200 s. The heartbeat speaks once nothing
    /// was said for HEARTBEAT_S, naming each start's work, and never after the end.
    #[test]
    fn issue_35_the_heartbeat_speaks_after_ten_quiet_seconds() {
        let t0 = Instant::now();
        let at = |s: f64| t0 + std::time::Duration::from_secs_f64(s);
        let mut d = Doing { said: Some(t0), began: Some(t0), ..Doing::default() };
        assert_eq!(d.due(at(9.9)), None);
        assert_eq!(d.due(at(10.0)).as_deref(), Some("still preparing the initial points (10 s)"));
        assert_eq!(d.due(at(15.0)), None, "said at 10 s");
        d.work.insert(1, ("UCJ trajectory (P4) of iteration 2".into(), at(12.0)));
        assert_eq!(
            d.due(at(20.0)).as_deref(),
            Some("still planning (20 s): [start 1] UCJ trajectory (P4) of iteration 2 for 8 s")
        );
        d.over = true;
        assert_eq!(d.due(at(100.0)), None);
        assert_eq!(Doing::default().due(at(100.0)), None, "silent before the planning begins");
    }

    /// Regression (issue 35): "[start 2] failed: power (P2) block: clarabel ended with status
    /// InsufficientProgress" and "… the uirs tracking program failed: clarabel ended with
    /// status AlmostPrimalInfeasible (primal residual 4.0e-7)" on the screen.
    #[test]
    fn issue_35_progress_lines_carry_no_solver_words() {
        let status = "clarabel ended with status InsufficientProgress (primal residual 4.0e-7)".to_string();
        let run = |maee: Option<f64>| StartRun {
            index: 2,
            label: "circles".into(),
            initial_maee: maee,
            maee,
            error: Some(status.clone()),
            outer_iterations: 1,
            raced_out: None,
            wall_s: 1.0,
            solver_s: 0.5,
            conic_solves: 3,
            ipm_iterations: 40,
        };
        let errors = [
            PlanError::Block {
                block: BlockKind::Power,
                slot: None,
                problem: BlockProblem::from(ConicError::Status {
                    status: "InsufficientProgress (primal residual 4.0e-7)".into(),
                    stats: Default::default(),
                }),
            },
            PlanError::Block {
                block: BlockKind::Power,
                slot: Some(7),
                problem: BlockProblem::from(ConicError::Status {
                    status: "InsufficientProgress (primal residual 4.0e-7)".into(),
                    stats: Default::default(),
                }),
            },
            PlanError::TourTracking { tour: "window tour 0-1".into(), craft: Craft::Uirs, problem: status.clone() },
        ];
        for e in &errors {
            for maee in [None, Some(10.0)] {
                let line = start_done(&run(maee), Some(e));
                assert!(!line.contains("clarabel") && !line.contains("status") && !line.contains("residual"), "{line}");
            }
        }
        assert_eq!(
            start_done(&run(None), Some(&errors[1])),
            "failed: the power (P2) block found no usable solution in slot 7"
        );
        assert!(start_done(&run(None), Some(&errors[2]))
            .contains("the UIRS cannot fly the window tour 0-1 within its limits"));
    }
}
