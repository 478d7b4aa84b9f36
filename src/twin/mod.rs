//! The digital twin: flies a plan in rapier3d, checks collisions and line of sight with
//! parry3d, evaluates every slot's THz links from the flown positions and Monte-Carlo Willie
//! radiometers, and reports where the plan's promises hold and where they break.
//!
//! scene + plan → [`flight::fly`] → [`collide::check_flight`] → per-slot links and
//! radiometers → [`Report`]. Every random draw comes from a ChaCha stream fixed by the seed,
//! the slot and the Willie, so the report does not depend on the number of threads.

pub mod closed_loop;
pub mod collide;
pub mod events;
pub mod flight;
pub mod link;
pub mod report;

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::los::Link;
use crate::model::covert::WillieLink;
use crate::model::radiometer::{self, ChannelUses, EmpiricalDetection, Hypothesis, Sampling};
use crate::plan::{self, Plan};
use crate::scene::Scene;
use crate::settings::{Covertness, ObjectiveOver};
use flight::Flight;
pub use report::{
    BlockedIn, BlockedLink, Listener, Radiometers, Report, SlotFlag, SlotRow, Summary, Unjammed, WillieRow,
    REPORT_FORMAT,
};

/// A plan that does not belong to the scene.
#[derive(Debug, thiserror::Error)]
pub enum TwinError {
    #[error("the plan does not belong to the scene: {0}")]
    Mismatch(crate::verify::Misfit),
    #[error("trials: {0}")]
    Trials(String),
    /// The verifier found violations and the caller did not allow them.
    #[error("the plan breaks {} of its constraints (fly it anyway with --allow-violations):\n{}", .0.len(), .0.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n"))]
    PlanViolations(Vec<crate::verify::Check>),
}

/// The most Monte-Carlo trials per hypothesis the twin takes (the scene's own limit too).
pub use crate::scene::MAX_TRIALS;

/// Overrides of the scene's simulation settings.
#[derive(Debug, Clone, Copy, Default)]
pub struct Options {
    pub trials: Option<usize>,
    pub seed: Option<u64>,
    pub channel_uses: Option<ChannelUses>,
    pub sampling: Option<Sampling>,
    /// Fly a plan that fails `verify` (its violations go into the report) instead of
    /// refusing it.
    pub allow_violations: bool,
    /// Fly in closed loop, re-planning in flight (None: the scene's `[simulation]` says;
    /// open loop where it does not).
    pub replan: Option<closed_loop::Replanning>,
    /// Fly open loop whatever the scene says (`--open-loop`).
    pub open_loop: bool,
}

/// The scene the twin judges every slot in: the mission's with every Willie that appears
/// among its wardens ([`events::flown_scene`]), and the surface it flies (`[simulation.surface]`,
/// or the plan's `[irs]`) with the hardware's phase errors drawn from the seed.
pub fn flown_scene(scene: &Scene) -> Scene {
    let mut flown = events::flown_scene(scene).into_owned();
    let mut surface = scene.simulation.surface.unwrap_or(scene.irs.surface);
    surface.phase_error_seed = Some(scene.simulation.seed);
    flown.irs.surface = surface;
    flown
}

/// Refuses a plan made for another scene (or of another shape).
pub fn check_plan_fits(scene: &Scene, plan: &Plan) -> Result<(), TwinError> {
    crate::verify::fits(scene, plan).map_err(TwinError::Mismatch)
}

/// Flies and evaluates `plan`. Returns the report and the flight (for the recording).
pub fn simulate(scene: &Scene, plan: &Plan, options: Options) -> Result<(Report, Flight), TwinError> {
    simulate_with_progress(scene, plan, options, &|_, _| {})
}

/// [`simulate`], calling `progress(slots done, slots)` as the radiometer slots finish (from
/// any thread; long runs of many trials show progress this way).
pub fn simulate_with_progress(
    scene: &Scene,
    plan: &Plan,
    options: Options,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Report, Flight), TwinError> {
    check_plan_fits(scene, plan)?;
    simulate_verified(scene, plan, &crate::verify::verify(scene, plan), options, progress)
}

/// [`simulate_with_progress`] of a plan already verified (`verification` is
/// `verify::verify(scene, plan)`; the pipeline verifies once).
pub fn simulate_verified(
    scene: &Scene,
    plan: &Plan,
    verification: &crate::verify::Verification,
    options: Options,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Report, Flight), TwinError> {
    check_plan_fits(scene, plan)?;
    // `--seed` seeds every draw, the gusts' too.
    let seeded;
    let scene = match options.seed {
        Some(seed) if seed != scene.simulation.seed => {
            seeded =
                Scene { simulation: crate::scene::SimulationSettings { seed, ..scene.simulation }, ..scene.clone() };
            &seeded
        }
        _ => scene,
    };
    // The twin flies only what the verifier passes, unless told otherwise: its verdicts on
    // an unverified plan would say "covert" about a plan that is not.
    let failures: Vec<crate::verify::Check> = verification.failures().cloned().collect();
    if !failures.is_empty() && !options.allow_violations {
        return Err(TwinError::PlanViolations(failures));
    }
    let plan_violations: Vec<String> = failures.iter().map(ToString::to_string).collect();
    let trials = options.trials.unwrap_or(scene.simulation.trials);
    if !(2..=MAX_TRIALS).contains(&trials) {
        return Err(TwinError::Trials(format!("{trials} per hypothesis; the twin takes 2 to {MAX_TRIALS}")));
    }
    let radiometers = Radiometers {
        trials,
        seed: scene.simulation.seed,
        uses: options.channel_uses.unwrap_or(scene.simulation.channel_uses),
        sampling: options.sampling.unwrap_or(Sampling::Gamma),
    };
    // Fly (in open or closed loop), check the flight, evaluate every slot (in parallel) with
    // the plan in force when it was flown, report.
    let replanning = if options.open_loop { None } else { options.replan.or_else(|| scene.simulation.replanning()) };
    let (flight, contacts, closed) = match replanning {
        None => {
            let (flight, contacts) = flight::fly(scene, plan);
            (flight, contacts, None)
        }
        Some(r) => {
            let (flight, contacts, closed) = closed_loop::fly(scene, plan, r);
            (flight, contacts, Some(closed))
        }
    };
    let (violations, checks) = collide::check_flight(scene, &flight, &contacts);
    let flown_plan = closed.as_ref().map(|c| Plan { slots: c.slots.clone(), ..plan.clone() });
    let in_force = flown_plan.as_ref().unwrap_or(plan);
    let rate_planned: Vec<f64> = match &closed {
        Some(c) => c.rate_planned.clone(),
        None => {
            (0..scene.slots).map(|n| plan::slot_rate_on(scene, plan.solver.objective_over, &plan.slots, n)).collect()
        }
    };
    let done = std::sync::atomic::AtomicUsize::new(0);
    // Every slot is judged with every listener there when it begins ([`events`]), on the
    // surface the twin flies.
    let flown_scene = flown_scene(scene);
    let rows: Vec<(SlotRow, Vec<(Link, usize)>)> = (0..scene.slots)
        .into_par_iter()
        .map(|n| {
            let absent = events::absent(scene, n);
            let row = slot_row(&flown_scene, in_force, &flight, n, (rate_planned[n], absent), radiometers);
            progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1, scene.slots);
            row
        })
        .collect();
    let mut report =
        Report::assemble(scene, plan, &flight, (violations.list, checks), rows, plan_violations, radiometers);
    report.closed_loop = closed.map(report::ClosedLoopReport::of);
    Ok((report, flight))
}

/// Slot `n` of the plan in force as flown: its gains and Bob's link at the flown positions
/// and averaged over the slot's window, each Willie's radiometer, its flags, and the links
/// blocked at some instant of its window (which a shortfall of its average may come from).
/// `rate_planned_bps` is Bob's rate as the plan that flew the slot counts it; the listeners
/// `absent` are not there (an event's: a Bob among them receives nothing).
fn slot_row(
    scene: &Scene,
    plan: &Plan,
    flight: &Flight,
    n: usize,
    (rate_planned_bps, absent): (f64, Vec<usize>),
    radiometers: Radiometers,
) -> (SlotRow, Vec<(Link, usize)>) {
    let listeners = scene.listener_count();
    let bandwidth = scene.radio.bandwidth_hz;
    let s = &plan.slots[n];
    let i = flight.slot_index(n);
    let q_r = Vector3::from(flight.uirs[i].q);
    let q_j = Vector3::from(flight.ucj[i].q);
    let gains = link::flown_gains(scene, s, &q_r, &q_j);
    let average = link::flown_average(scene, s, flight, n);
    let blocked = average.blocked.clone();
    // A slot whose powers or phases break their boxes as verify judges them (flown with
    // --allow-violations) is not evaluated: its ζ*, thresholds and rates would be numbers of
    // no meaning. Within verify's tolerance a power may lie a hair outside its range; the
    // radios send what their range allows.
    let valid = crate::verify::slot_boxes_hold(scene, s);
    let pw = &scene.power;
    let (p_a, p_j) = (s.p_a.clamp(0.0, pw.p_a_max_w), s.p_j_hat.clamp(0.0, pw.p_j_max_w));
    let bob = gains.bob(scene, s.ue, p_a, p_j);
    let power_flown_w = flown_power(scene, plan.solver.objective_over, flight, n);
    let willies: Vec<WillieRow> = scene
        .willies(s.ue)
        .filter(|m| valid && !absent.contains(m))
        .map(|m| {
            // What the radiometer integrates: the slot's mean powers as flown.
            let exact = average.willie(scene, m, p_a, p_j, Covertness::Exact);
            let bound = average.willie(scene, m, p_a, p_j, Covertness::Bound);
            let instant = gains.willie_exact(scene, m, p_a, p_j).zeta_star();
            let worst_instant = average.worst_instant_zeta(m, p_a, p_j, Covertness::Exact);
            willie_row(scene, (n * listeners + m) as u64, m, (&exact, &bound), (instant, worst_instant), radiometers)
        })
        .collect();
    let bob_gone = absent.contains(&s.ue);
    // Bob's array gain at the slot instant against the ideal surface's co-phased L², on a
    // surface that is not the ideal one.
    let bob_gain_loss_db = (!scene.irs.surface.is_ideal() && valid && s.p_a > 0.0).then(|| {
        let l = scene.irs.elements() as f64;
        10.0 * (l * l / gains.array[s.ue].max(f64::MIN_POSITIVE)).log10()
    });
    let rate_planned_bps = if valid { rate_planned_bps } else { 0.0 };
    let rate = |r: f64| if valid && !bob_gone { r } else { 0.0 };
    let rate_flown_bps = rate(average.mean_rate_lower_bound(scene, p_a, p_j));
    let mut flags: Vec<SlotFlag> =
        blocked.iter().map(|&(link, building)| SlotFlag::Blocked { link, building }).collect();
    if !valid {
        flags.push(SlotFlag::Invalid);
    }
    if bob_gone && p_a > 0.0 {
        flags.push(SlotFlag::BobGone);
    }
    flags.extend(
        willies.iter().filter(|w| !w.covert).map(|w| SlotFlag::NotCovert { willie: Listener::of(scene, w.ue) }),
    );
    flags.extend(
        willies
            .iter()
            .filter(|w| w.zeta_exact < 1.0 - scene.epsilon)
            .map(|w| SlotFlag::ZetaShort { willie: Listener::of(scene, w.ue) }),
    );
    if rate_flown_bps < 0.99 * rate_planned_bps {
        flags.push(SlotFlag::RateLoss);
    }
    let row = SlotRow {
        slot: n,
        time_s: flight.time_s[i],
        ue: s.ue,
        q_r_planned: s.q_r,
        q_r_flown: q_r.into(),
        q_j_planned: s.q_j,
        q_j_flown: q_j.into(),
        rate_planned_bps,
        rate_flown_bps,
        rate_flown_instant_bps: rate(bob.rate_lower_bound(bandwidth)),
        mean_rate_flown_bps: rate(bob.mean_rate(bandwidth)),
        power_flown_w,
        jam_received_w: gains.jam.iter().map(|g| if valid { g * p_j } else { 0.0 }).collect(),
        blocked: blocked.iter().map(|&(link, building)| BlockedIn { link, building }).collect(),
        willies,
        absent,
        bob_gain_loss_db,
        flags,
    };
    (row, blocked)
}

/// Both UAVs' propulsion in slot `n` as flown, over the window the plan counts the slot's
/// power over (its objective's).
pub fn flown_power(scene: &Scene, objective_over: ObjectiveOver, flight: &Flight, n: usize) -> f64 {
    let t_n = scene.slot_time(n);
    let (t0, t1) = match objective_over {
        ObjectiveOver::SlotMean => (t_n - 0.5 * scene.slot_s, t_n + 0.5 * scene.slot_s),
        ObjectiveOver::Waypoint => (t_n, t_n + scene.slot_s),
    };
    flight.mean_power(plan::hover_power(scene), t0, t1)
}

/// Willie `m`'s row of one slot: ζ* of the slot's mean powers as flown (`exact`, `bound`),
/// the exact ζ* at the slot instant and at its worst instant, and its radiometer on RNG
/// stream `stream`: a threshold learned on one set of samples, its errors measured on a
/// second, independent one.
fn willie_row(
    scene: &Scene,
    stream: u64,
    m: usize,
    (exact, bound): (&WillieLink, &WillieLink),
    (instant, worst_instant): (f64, f64),
    radiometers: Radiometers,
) -> WillieRow {
    let Radiometers { trials, seed, uses, sampling } = radiometers;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    let mut draw = |h| -> Vec<f64> {
        (0..trials).map(|_| radiometer::sample_statistic(exact, h, uses, sampling, &mut rng)).collect()
    };
    let (learn0, learn1) = (draw(Hypothesis::H0), draw(Hypothesis::H1));
    let (test0, test1) = (draw(Hypothesis::H0), draw(Hypothesis::H1));
    let learned: EmpiricalDetection = radiometer::best_threshold(&learn0, &learn1);
    let e = radiometer::evaluate_threshold(&test0, &test1, learned.threshold);
    let ci = e.error_ci95();
    WillieRow {
        ue: m,
        zeta_bound: bound.zeta_star(),
        zeta_exact: exact.zeta_star(),
        zeta_exact_instant: instant,
        zeta_exact_worst_instant: worst_instant,
        threshold_w: learned.threshold,
        false_alarm: e.false_alarm,
        false_alarm_ci: e.false_alarm_ci95(),
        missed_detection: e.missed_detection,
        missed_detection_ci: e.missed_detection_ci95(),
        detection_error: e.error(),
        error_ci: ci,
        detection_error_in_sample: learned.error(),
        covert: ci[1] >= 1.0 - scene.epsilon,
    }
}
