//! The twin's report: one row per slot (the links and each Willie's radiometer as flown),
//! the summary aggregated from them, and the text `simulate` and `run` print.

use serde::Serialize;

use super::collide::{FlightChecks, Violation};
use super::flight::{self, Flight};
use crate::los::Link;
use crate::model::irs::Surface;
use crate::model::radiometer::{ChannelUses, Sampling};
use crate::plan::{Metrics, Plan, Scheme};
use crate::scene::{DesignWind, Happening, Scene, Wind};
use crate::settings::CovertOver;

/// The radiometers' settings: Monte-Carlo trials per hypothesis, the seed of their streams,
/// the channel uses and how the statistic is drawn.
#[derive(Debug, Clone, Copy)]
pub struct Radiometers {
    pub trials: usize,
    pub seed: u64,
    pub uses: ChannelUses,
    pub sampling: Sampling,
}

/// Willie's detection in one slot, analytical and empirical.
#[derive(Debug, Clone, Serialize)]
pub struct WillieRow {
    /// The listener: UE m for m < K, warden m − K after ([`Listener::of`]).
    pub ue: usize,
    /// ζ* with the planner's L² bound, of the slot's mean received powers as flown (the
    /// radiometer integrates over the slot while the UAVs move, the phases held).
    pub zeta_bound: f64,
    /// ζ* with the exact array factor of the plan's phases, of the slot's mean powers as
    /// flown: the covertness verdict.
    pub zeta_exact: f64,
    /// The exact ζ* at the slot instant's flown positions alone (how a slot was judged
    /// before format 3), and at the slot's worst instant.
    pub zeta_exact_instant: f64,
    pub zeta_exact_worst_instant: f64,
    /// Willie's best threshold, learned on one set of samples (`trials` per hypothesis)...
    pub threshold_w: f64,
    /// ...and its error rates on a second, independent set: unbiased for the error of the
    /// threshold Willie would actually use.
    pub false_alarm: f64,
    /// 95 % Wilson intervals of the two rates.
    pub false_alarm_ci: [f64; 2],
    pub missed_detection: f64,
    pub missed_detection_ci: [f64; 2],
    pub detection_error: f64,
    /// Interval of `detection_error` with at least 95 % coverage (97.5 % Wilson intervals of
    /// the two independent rates, summed).
    pub error_ci: [f64; 2],
    /// FA + MD of the best threshold on the learning samples themselves: optimistic, since
    /// the threshold was chosen to fit them.
    pub detection_error_in_sample: f64,
    /// The CI reaches 1 − ε: this Willie cannot be shown to beat the covertness requirement.
    pub covert: bool,
}

/// One slot of the report.
#[derive(Debug, Clone, Serialize)]
pub struct SlotRow {
    pub slot: usize,
    pub time_s: f64,
    pub ue: usize,
    pub q_r_planned: [f64; 3],
    pub q_r_flown: [f64; 3],
    pub q_j_planned: [f64; 3],
    pub q_j_flown: [f64; 3],
    /// R^lb as planned, and as flown: averaged over the slot's flown window (blocked links
    /// carry nothing), and at the slot instant alone.
    pub rate_planned_bps: f64,
    pub rate_flown_bps: f64,
    pub rate_flown_instant_bps: f64,
    /// E[W log2(1 + SINR)] over p_j ~ U[0, p̂_j], at the slot instant as flown.
    pub mean_rate_flown_bps: f64,
    /// Both UAVs' mean propulsion power as flown, over the window the plan counts the slot's
    /// power over (`solver.objective_over`).
    pub power_flown_w: f64,
    /// Peak jamming received by every UE, p̂_j·g_jk at the flown positions (0 where a building
    /// blocks the UCJ's link), W.
    pub jam_received_w: Vec<f64>,
    /// The links buildings blocked at some instant of this slot's window, and by which
    /// building.
    pub blocked: Vec<BlockedIn>,
    pub willies: Vec<WillieRow>,
    /// The listeners not there in this slot (events: UEs gone, Willies yet to appear).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub absent: Vec<usize>,
    /// On a surface other than the ideal one, in a slot that transmits: Bob's array gain at
    /// the slot instant below L² (the ideal surface co-phased to him there), dB.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bob_gain_loss_db: Option<f64>,
    /// What went wrong in the slot, if anything.
    pub flags: Vec<SlotFlag>,
}

/// Something the twin found wrong in one slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "flag", rename_all = "snake_case")]
pub enum SlotFlag {
    /// A link a building blocks.
    Blocked {
        #[serde(flatten)]
        link: Link,
        building: usize,
    },
    /// This Willie detects more often than 1 − ε allows (the Monte Carlo's interval).
    NotCovert {
        #[serde(flatten)]
        willie: Listener,
    },
    /// This Willie's exact ζ* of the slot's mean powers as flown is below 1 − ε.
    ZetaShort {
        #[serde(flatten)]
        willie: Listener,
    },
    /// The flown rate fell below 99 % of the planned one.
    RateLoss,
    /// The slot transmits to a UE that has left (an event): no one receives it.
    BobGone,
    /// The slot's powers or phases break their boxes (a plan flown with --allow-violations):
    /// not evaluated, no rate, and not covert.
    Invalid,
}

impl std::fmt::Display for SlotFlag {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SlotFlag::Blocked { link, building } => write!(f, "{link} blocked by buildings[{building}]"),
            SlotFlag::NotCovert { willie } => write!(f, "{willie} detects"),
            SlotFlag::ZetaShort { willie } => write!(f, "{willie}'s exact ζ* below 1 − ε"),
            SlotFlag::RateLoss => write!(f, "flown rate below 99 % of planned"),
            SlotFlag::BobGone => write!(f, "transmits to a UE that has left"),
            SlotFlag::Invalid => write!(f, "powers or phases out of their range: not evaluated"),
        }
    }
}

/// A Willie by name: a UE, or a warden (a Willie that is no UE); ordered as listeners are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(untagged)]
pub enum Listener {
    Ue { ue: usize },
    Warden { warden: usize },
}

impl Listener {
    /// Listener `m` of `scene` (UE m for m < K, warden m − K after).
    pub fn of(scene: &Scene, m: usize) -> Listener {
        let k = scene.ues.len();
        if m < k {
            Listener::Ue { ue: m }
        } else {
            Listener::Warden { warden: m - k }
        }
    }
}

impl std::fmt::Display for Listener {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Listener::Ue { ue } => write!(f, "UE {ue}"),
            Listener::Warden { warden } => write!(f, "warden {warden}"),
        }
    }
}

/// A link a building blocked in one slot.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct BlockedIn {
    #[serde(flatten)]
    pub link: Link,
    pub building: usize,
}

/// A blocked link over a run of slots.
#[derive(Debug, Clone, Serialize)]
pub struct BlockedLink {
    #[serde(flatten)]
    pub link: Link,
    pub building: usize,
    pub start_slot: usize,
    pub end_slot: usize,
    pub start_s: f64,
    pub end_s: f64,
}

/// The report's summary.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub maee_planned: f64,
    pub maee_flown: f64,
    pub mact_planned_bps: f64,
    pub mact_flown_bps: f64,
    pub apc_planned_w: f64,
    pub apc_flown_w: f64,
    /// Slots whose every Willie's empirical error reaches 1 − ε within its CI.
    pub covert_slot_fraction: f64,
    /// Slots whose every Willie's exact ζ* of the slot's mean powers as flown reaches 1 − ε:
    /// the analytic verdict, which sees shortfalls too small for the trials to resolve.
    pub exact_covert_slot_fraction: f64,
    /// The same judged at the slot instants alone (the verdict before format 3).
    pub exact_covert_instant_fraction: f64,
    /// The least exact ζ* over every (slot, Willie) pair, slot-averaged as flown (1 with no
    /// Willie), and the least at any instant.
    pub min_zeta_exact: f64,
    pub min_zeta_exact_worst_instant: f64,
    /// Where the plan judged covertness (`solver.covert_over`).
    pub covert_over: crate::settings::CovertOver,
    /// How far a UAV moves from its waypoint within a slot at most (v_max·δt/2).
    pub slot_travel_m: f64,
    /// The flown reference passes within this of every planned waypoint (a_max·δt²/8), on
    /// top of the tracking error: the position error an exact-leakage plan must be planned
    /// against (`position_margin_m`) to stay covert as flown.
    pub waypoint_deviation_m: f64,
    /// The plan's own `position_margin_m`.
    pub position_margin_m: f64,
    /// (slot, Willie) pairs whose empirical error lies within its CI of ζ* (exact).
    pub zeta_match_fraction: f64,
    /// Pairs whose empirical error reaches ζ* (exact) within its CI.
    pub zeta_at_least_fraction: f64,
    pub max_tracking_error_m: f64,
    pub max_accel_mps2: f64,
    pub max_speed_mps: f64,
    pub min_uav_separation_m: f64,
    pub min_uav_clearance_m: f64,
    pub violations: Vec<Violation>,
    pub blocked_links: Vec<BlockedLink>,
    /// Runs of slots in which a Willie hears the UIRS while a building blocks the UCJ's path
    /// to it, so that it detects (ζ* short of 1 − ε): the cause of those shortfalls.
    pub unjammed: Vec<Unjammed>,
    /// Slots whose exact ζ* falls short for some Willie that line of sight does not explain
    /// (where the slot's motion, the waypoint deviation or the position margin is the cause).
    pub zeta_short_other_slots: usize,
}

/// A Willie heard unjammed over a run of slots, and the building that shadows it.
#[derive(Debug, Clone, Serialize)]
pub struct Unjammed {
    #[serde(flatten)]
    pub willie: Listener,
    pub building: usize,
    pub start_slot: usize,
    pub end_slot: usize,
}

/// What the twin measured.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// [`REPORT_FORMAT`].
    pub format: u32,
    pub scene: String,
    pub scheme: Scheme,
    pub epsilon: f64,
    pub trials: usize,
    pub channel_uses: ChannelUses,
    pub seed: u64,
    pub physics_step_s: f64,
    /// The wind the twin flew in, and the one the plan was made for (absent: still air).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wind: Option<Wind>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub design_wind: Option<DesignWind>,
    /// What `verify` found wrong with the plan (one line each); empty for a verified plan.
    /// A report with any is a report on a plan that breaks its own constraints.
    pub plan_violations: Vec<String>,
    pub summary: Summary,
    /// A closed-loop flight's re-plans (absent: flown open loop).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_loop: Option<ClosedLoopReport>,
    /// The scene's events and what they did to the flight (absent: none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<EventReport>,
    /// The surface flown, where it is not the paper's ideal one (absent: ideal).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub surface: Option<SurfaceReport>,
    pub slots: Vec<SlotRow>,
}

/// The reflecting surface as flown: what it is, against what the plan was made for, and what
/// it did to Bob's gain and to covertness.
#[derive(Debug, Clone, Serialize)]
pub struct SurfaceReport {
    pub flown: Surface,
    pub planned: Surface,
    /// Whether the twin flew another surface than the plan's (`[simulation.surface]`).
    pub mismatch: bool,
    /// Over the slots that transmit, Bob's array gain at the slot instant below the ideal
    /// surface's L², dB: mean and most.
    pub mean_bob_gain_loss_db: f64,
    pub max_bob_gain_loss_db: f64,
    /// Slots where some Willie's exact ζ* as flown falls below 1 − ε.
    pub zeta_short_slots: Vec<usize>,
}

impl SurfaceReport {
    fn of(scene: &Scene, flown: Surface, rows: &[(SlotRow, Vec<(Link, usize)>)]) -> Option<SurfaceReport> {
        let planned = scene.irs.surface;
        if flown.is_ideal() && planned.is_ideal() {
            return None;
        }
        let losses: Vec<f64> = rows.iter().filter_map(|(r, _)| r.bob_gain_loss_db).collect();
        let mean = if losses.is_empty() { 0.0 } else { losses.iter().sum::<f64>() / losses.len() as f64 };
        let planned_cmp = Surface { phase_error_seed: None, ..planned };
        Some(SurfaceReport {
            flown: Surface { phase_error_seed: None, ..flown },
            planned,
            mismatch: Surface { phase_error_seed: None, ..flown } != planned_cmp,
            mean_bob_gain_loss_db: mean,
            max_bob_gain_loss_db: losses.iter().copied().fold(0.0, f64::max),
            zeta_short_slots: rows
                .iter()
                .map(|(r, _)| r)
                .filter(|r| r.willies.iter().any(|w| w.zeta_exact < 1.0 - scene.epsilon))
                .map(|r| r.slot)
                .collect(),
        })
    }

    fn to_text(&self) -> String {
        let mut t = format!(
            "surface flown: {}{}; Bob's gain {:.2} dB below the ideal surface's on average ({:.2} dB at most)",
            self.flown,
            if self.mismatch { format!(", not the plan's ({})", self.planned) } else { String::new() },
            self.mean_bob_gain_loss_db,
            self.max_bob_gain_loss_db
        );
        if self.zeta_short_slots.is_empty() {
            t.push_str("; covert as flown in every slot\n");
        } else {
            t.push_str(&format!(
                "; covertness breaks as flown (exact ζ* below 1 − ε) in {} slots: {}\n",
                self.zeta_short_slots.len(),
                slot_ranges(&self.zeta_short_slots)
            ));
        }
        t
    }
}

/// One event of the scene as flown.
#[derive(Debug, Clone, Serialize)]
pub struct EventReport {
    pub at_s: f64,
    pub what: Happening,
    /// The first slot it takes effect in (N: none).
    pub from_slot: usize,
    /// The listener it concerns: the UE that leaves, or the warden the Willie is.
    pub listener: Listener,
    /// The slots from then on that it breaks: for a Willie that appears, those it detects in
    /// or whose exact ζ* falls below 1 − ε for it; for a UE that leaves, those that transmit
    /// to it.
    pub broken_slots: Vec<usize>,
}

impl EventReport {
    fn of(scene: &Scene, index: usize, rows: &[(SlotRow, Vec<(Link, usize)>)]) -> EventReport {
        let e = scene.events[index];
        let m = super::events::listener(scene, index);
        let from_slot = super::events::from_slot(scene, e.at_s);
        let broken = |r: &SlotRow| match e.what {
            Happening::WillieAppears { .. } => {
                r.willies.iter().any(|w| w.ue == m && (!w.covert || w.zeta_exact < 1.0 - scene.epsilon))
            }
            Happening::UeLeaves { .. } => r.flags.contains(&SlotFlag::BobGone),
        };
        EventReport {
            at_s: e.at_s,
            what: e.what,
            from_slot,
            listener: Listener::of(scene, m),
            broken_slots: rows
                .iter()
                .map(|(r, _)| r)
                .filter(|r| r.slot >= from_slot && broken(r))
                .map(|r| r.slot)
                .collect(),
        }
    }

    fn to_text(&self) -> String {
        let what = match self.what {
            Happening::WillieAppears { position_m: q } => {
                format!("a Willie appears at ({:.1}, {:.1}) m as {}", q.x, q.y, self.listener)
            }
            Happening::UeLeaves { .. } => format!("{} leaves", self.listener),
        };
        let verdict = match (self.what, self.broken_slots.is_empty()) {
            (Happening::WillieAppears { .. }, true) => "covert toward it in every slot after".to_string(),
            (Happening::WillieAppears { .. }, false) => {
                format!(
                    "NOT covert toward it in {} slots: {}",
                    self.broken_slots.len(),
                    slot_ranges(&self.broken_slots)
                )
            }
            (Happening::UeLeaves { .. }, true) => "no slot after transmits to it".to_string(),
            (Happening::UeLeaves { .. }, false) => format!(
                "{} slots after transmit to no one: {}",
                self.broken_slots.len(),
                slot_ranges(&self.broken_slots)
            ),
        };
        format!("event at {} s (from slot {}): {what}; {verdict}\n", self.at_s, self.from_slot)
    }
}

/// Ascending slots as runs: "3–7, 9, 12–13".
fn slot_ranges(slots: &[usize]) -> String {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for &n in slots {
        match runs.last_mut() {
            Some(r) if r.1 + 1 == n => r.1 = n,
            _ => runs.push((n, n)),
        }
    }
    let text: Vec<String> =
        runs.iter().map(|&(a, b)| if a == b { a.to_string() } else { format!("{a}–{b}") }).collect();
    text.join(", ")
}

/// What the closed loop did: when it re-planned, why, what each re-plan cost and expected.
#[derive(Debug, Clone, Serialize)]
pub struct ClosedLoopReport {
    pub every_s: f64,
    pub tracking_m: f64,
    /// Re-plans flown, and refused (the plan in force flown on).
    pub flown: usize,
    pub refused: usize,
    /// The mission's mAEE the last re-plan flown expects (the plan's where none was).
    pub maee_expected: Option<f64>,
    /// The longest and the mean compute time of a re-plan, s, against the slot's δt.
    pub max_compute_s: f64,
    pub mean_compute_s: f64,
    pub replans: Vec<super::closed_loop::Replan>,
}

impl ClosedLoopReport {
    /// Its lines in the printed summary: the re-plans, their compute against the time
    /// between them, what the last expects, and each refused one.
    pub fn to_text(&self) -> String {
        let mut t = format!(
            "closed loop: {} re-plans flown, {} refused (every {} s, or past {} m off the path); compute {:.2} s mean, {:.2} s at most against {} s between re-plans ({}); --open-loop flies the plan as given\n",
            self.flown,
            self.refused,
            self.every_s,
            self.tracking_m,
            self.mean_compute_s,
            self.max_compute_s,
            self.every_s,
            if self.max_compute_s <= self.every_s { "keeps up with real time" } else { "slower than real time" },
        );
        if let Some(m) = self.maee_expected {
            t.push_str(&format!("the last re-plan flown expects mAEE {m:.2} bits/J (the slots before it as flown)\n"));
        }
        for r in self.replans.iter().filter(|r| r.refused.is_some()) {
            t.push_str(&format!(
                "  refused at {:.2} s (slot {}): {}\n",
                r.at_s,
                r.first_slot,
                r.refused.as_deref().unwrap_or_default()
            ));
        }
        t
    }

    pub fn of(c: super::closed_loop::ClosedLoop) -> ClosedLoopReport {
        let r = &c.replans;
        let flown = r.iter().filter(|x| x.refused.is_none()).count();
        let compute: Vec<f64> = r.iter().map(|x| x.compute_s).collect();
        ClosedLoopReport {
            every_s: c.replanning.every_s,
            tracking_m: c.replanning.tracking_m,
            flown,
            refused: r.len() - flown,
            maee_expected: r.iter().rev().find_map(|x| x.maee_expected),
            max_compute_s: compute.iter().copied().fold(0.0, f64::max),
            mean_compute_s: if compute.is_empty() { 0.0 } else { compute.iter().sum::<f64>() / compute.len() as f64 },
            replans: c.replans,
        }
    }
}

/// The format of report.json this build writes (1: without the field; 2: ζ* and rates at the
/// slot instants; 3: averaged over each slot's flown window, with the instants beside them;
/// 4: each slot's power over the window its plan counts it over, and APC their mean; 5: the
/// twin's wind and the plan's design wind; 6: a closed-loop flight's `closed_loop`, each
/// slot's planned figures from the plan in force when it was flown; 7: `events`, each slot's
/// `absent` listeners, wardens among the Willies; a surface other than the ideal one's
/// `surface` and each slot's `bob_gain_loss_db`).
pub const REPORT_FORMAT: u32 = 7;

impl Report {
    /// The report of `plan` flown as `flight`: the slots' rows (each with the links blocked
    /// in its window) aggregated into the summary.
    pub(super) fn assemble(
        scene: &Scene,
        plan: &Plan,
        flight: &Flight,
        (violations, checks): (Vec<Violation>, FlightChecks),
        rows: Vec<(SlotRow, Vec<(Link, usize)>)>,
        plan_violations: Vec<String>,
        radiometers: Radiometers,
    ) -> Report {
        let planned = plan.evaluate(scene);
        // A UE that leaves is out of the flown minima (what it had is in its slots' rows).
        let staying: Vec<bool> = (0..scene.ues.len()).map(|k| super::events::stays(scene, k)).collect();
        let flown =
            Metrics::of_slots_among(&staying, rows.iter().map(|(r, _)| (r.ue, r.rate_flown_bps, r.power_flown_w)));
        let n = scene.slots as f64;
        let pairs: Vec<&WillieRow> = rows.iter().flat_map(|(r, _)| &r.willies).collect();
        let fraction = |f: &dyn Fn(&WillieRow) -> bool| {
            if pairs.is_empty() {
                1.0
            } else {
                pairs.iter().filter(|w| f(w)).count() as f64 / pairs.len() as f64
            }
        };
        let zeta_match_fraction = fraction(&|w| w.error_ci[0] <= w.zeta_exact && w.zeta_exact <= w.error_ci[1]);
        let zeta_at_least_fraction = fraction(&|w| w.error_ci[1] >= w.zeta_exact);
        // An invalid slot counts as not covert.
        let valid = |r: &SlotRow| !r.flags.contains(&SlotFlag::Invalid);
        let covert_slot_fraction =
            rows.iter().filter(|(r, _)| valid(r) && r.willies.iter().all(|w| w.covert)).count() as f64 / n;
        let share = |f: &dyn Fn(&WillieRow) -> f64| {
            rows.iter().filter(|(r, _)| valid(r) && r.willies.iter().all(|w| f(w) >= 1.0 - scene.epsilon)).count()
                as f64
                / n
        };
        let exact_covert_slot_fraction = share(&|w| w.zeta_exact);
        let exact_covert_instant_fraction = share(&|w| w.zeta_exact_instant);
        let min_zeta_exact = pairs.iter().map(|w| w.zeta_exact).fold(1.0, f64::min);
        let min_zeta_exact_worst_instant = pairs.iter().map(|w| w.zeta_exact_worst_instant).fold(1.0, f64::min);
        let blocked_links = merge_blocked(scene, &rows);
        let (unjammed, zeta_short_other_slots) = unjammed_runs(scene, &rows);
        let summary = Summary {
            maee_planned: planned.maee,
            maee_flown: flown.maee,
            mact_planned_bps: planned.mact_bps,
            mact_flown_bps: flown.mact_bps,
            apc_planned_w: planned.apc_w,
            // Over the slots' windows, as the plan counts its APC (`solver.objective_over`).
            apc_flown_w: flown.apc_w,
            covert_slot_fraction,
            exact_covert_slot_fraction,
            exact_covert_instant_fraction,
            min_zeta_exact,
            min_zeta_exact_worst_instant,
            covert_over: plan.solver.covert_over,
            slot_travel_m: scene.slot_travel_m(),
            waypoint_deviation_m: flight::waypoint_deviation_m(scene),
            position_margin_m: plan.solver.position_margin_m,
            zeta_match_fraction,
            zeta_at_least_fraction,
            max_tracking_error_m: checks.max_tracking_error_m,
            max_accel_mps2: checks.max_accel_mps2,
            max_speed_mps: checks.max_speed_mps,
            min_uav_separation_m: checks.min_separation_m,
            min_uav_clearance_m: checks.min_clearance_m,
            violations,
            blocked_links,
            unjammed,
            zeta_short_other_slots,
        };
        Report {
            format: REPORT_FORMAT,
            plan_violations,
            scene: scene.name.clone(),
            scheme: plan.scheme,
            epsilon: scene.epsilon,
            trials: radiometers.trials,
            channel_uses: radiometers.uses,
            seed: radiometers.seed,
            physics_step_s: flight.step_s,
            wind: scene.simulation.wind,
            design_wind: scene.design_wind,
            summary,
            closed_loop: None,
            events: (0..scene.events.len()).map(|i| EventReport::of(scene, i, &rows)).collect(),
            surface: SurfaceReport::of(scene, scene.simulation.surface.unwrap_or(scene.irs.surface), &rows),
            slots: rows.into_iter().map(|(r, _)| r).collect(),
        }
    }

    /// The short table `simulate` and `run` print: planned against flown, the covert
    /// verdicts, the flight's limits and its violations.
    pub fn to_text(&self) -> String {
        let r = self;
        let s = &r.summary;
        let mut t = String::new();
        if !r.plan_violations.is_empty() {
            t.push_str(&format!("WARNING: this plan FAILS verify ({} violations); the figures below are not a verdict on a valid plan:\n", r.plan_violations.len()));
            for v in &r.plan_violations {
                t.push_str(&format!("  {v}\n"));
            }
        }
        let invalid: Vec<usize> =
            r.slots.iter().filter(|x| x.flags.contains(&SlotFlag::Invalid)).map(|x| x.slot).collect();
        if let Some(first) = invalid.first() {
            t.push_str(&format!("WARNING: {} slots (the first: {first}) have powers or phases out of their range and were not evaluated: no rate, not covert\n", invalid.len()));
        }
        if let Some(w) = unforeseen_wind(r.wind, r.design_wind) {
            let how = if r.closed_loop.is_some() {
                "the re-plans take back the path it costs, within the plan's reserve"
            } else {
                "the difference is flown open loop"
            };
            t.push_str(&format!("WARNING: flown in a wind the plan was not made for ({w}): the plan's reserve and propulsion are its own wind's, and {how}\n"));
        }
        let mut row =
            |name: &str, planned: String, flown: String| t.push_str(&format!("{name:<28} {planned:>14} {flown:>14}\n"));
        row("", "planned".into(), "flown".into());
        row("mAEE (bits/J)", format!("{:.2}", s.maee_planned), format!("{:.2}", s.maee_flown));
        row("mACT (Mb/s)", format!("{:.4}", s.mact_planned_bps / 1e6), format!("{:.4}", s.mact_flown_bps / 1e6));
        row("APC (W)", format!("{:.2}", s.apc_planned_w), format!("{:.2}", s.apc_flown_w));
        if let Some(c) = &r.closed_loop {
            t.push_str(&c.to_text());
        }
        for e in &r.events {
            t.push_str(&e.to_text());
        }
        if let Some(sf) = &r.surface {
            t.push_str(&sf.to_text());
        }
        if r.events.iter().any(|e| matches!(e.what, Happening::UeLeaves { .. })) {
            t.push_str("flown mAEE and mACT are over the UEs that stay to the end\n");
        }
        t.push_str(&format!(
            "covert slots {:.1} % (ε = {}), ζ* matched in {:.1} % of (slot, Willie) pairs, {} trials, ℵ {:?}\n",
            100.0 * s.covert_slot_fraction,
            r.epsilon,
            100.0 * s.zeta_match_fraction,
            r.trials,
            r.channel_uses
        ));
        for u in &s.unjammed {
            let w = u.willie;
            t.push_str(&format!(
                "WARNING: {w} unjammed in slots {}–{}: UCJ→{w} blocked by buildings[{}] while UIRS→{w} is clear\n",
                u.start_slot, u.end_slot, u.building
            ));
        }
        // The slot's motion or the margin is blamed only where line of sight does not explain
        // the shortfall, nor a surface the plan was not made for.
        let surface_mismatch = r.surface.as_ref().is_some_and(|x| x.mismatch);
        if s.exact_covert_slot_fraction < 1.0 && s.zeta_short_other_slots > 0 && !surface_mismatch {
            let cause = match s.covert_over {
                CovertOver::Waypoint => format!(
                    "the plan was made covert at its waypoints only (solver.covert_over = \"waypoint\"), while within each slot the UAVs move up to {:.3} m and the slot's phases stay put: plan with covert_over = \"slot_mean\" (the default) or \"slot\"",
                    s.slot_travel_m
                ),
                CovertOver::SlotMean | CovertOver::Slot => format!(
                    "the UAVs flew up to {:.4} m from the plan's path ({:.4} m by the reference's a_max·δt²/8, {:.4} m tracking) and the plan's position margin is {} m",
                    s.waypoint_deviation_m + s.max_tracking_error_m,
                    s.waypoint_deviation_m,
                    s.max_tracking_error_m,
                    s.position_margin_m
                ),
            };
            t.push_str(&format!(
                "WARNING: exact ζ* of the slot's mean received powers as flown is below 1 − ε in {:.1} % of slots ({} not explained by line of sight; least {:.5}; least at any instant {:.5}): covert as planned, not as flown; {cause}\n",
                100.0 * (1.0 - s.exact_covert_slot_fraction),
                s.zeta_short_other_slots,
                s.min_zeta_exact,
                s.min_zeta_exact_worst_instant,
            ));
        }
        t.push_str(&format!(
            "max speed {:.4} m/s, max acceleration {:.4} m/s², max tracking error {:.4} m, min separation {:.3} m\n",
            s.max_speed_mps, s.max_accel_mps2, s.max_tracking_error_m, s.min_uav_separation_m
        ));
        t.push_str(&format!("{} violations, {} blocked-link intervals\n", s.violations.len(), s.blocked_links.len()));
        for v in s.violations.iter().take(10) {
            t.push_str(&format!("  {:?} {} {:.2}–{:.2} s: {}\n", v.kind, v.uav, v.start_s, v.end_s, v.detail));
        }
        t
    }
}

/// How the twin's wind exceeds the plan's design wind, if it does: another mean, stronger
/// gusts or more drag.
fn unforeseen_wind(wind: Option<Wind>, design: Option<DesignWind>) -> Option<String> {
    let w = DesignWind::from(wind?);
    let (mean, gust, drag) = design.map_or(([0.0; 3], 0.0, 0.0), |d| (d.mean_mps, d.gust_std_mps, d.drag_per_s));
    let designed = w.mean_mps == mean && w.gust_std_mps <= gust && w.drag_per_s <= drag;
    (!w.is_still() && !designed).then(|| {
        format!(
            "the twin's mean {:?} m/s, gusts σ {} m/s, drag {}/s; the plan's {:?} m/s, σ {} m/s, {}/s",
            w.mean_mps, w.gust_std_mps, w.drag_per_s, mean, gust, drag
        )
    })
}

/// The runs of [`Unjammed`] slots, and the count of slots with a shortfall they do not explain.
fn unjammed_runs(scene: &Scene, rows: &[(SlotRow, Vec<(Link, usize)>)]) -> (Vec<Unjammed>, usize) {
    let mut out: Vec<Unjammed> = Vec::new();
    let mut other = 0;
    for (r, blocked) in rows {
        let by = |link: Link| blocked.iter().find(|(l, _)| *l == link).map(|(_, b)| *b);
        let mut unexplained = false;
        // A Willie short of 1 − ε hears the UIRS (its leakage is not 0); the shortfall is the
        // building's where the UCJ's path to it is blocked at some instant of the slot. A
        // Willie that appeared in flight (after the scene's listeners) is its event's.
        let known = scene.listener_count();
        for w in r.willies.iter().filter(|w| w.ue < known && w.zeta_exact < 1.0 - scene.epsilon) {
            match by(Link::UcjUe { ue: w.ue }) {
                Some(building) => {
                    let willie = Listener::of(scene, w.ue);
                    match out
                        .iter_mut()
                        .rev()
                        .find(|u| u.willie == willie && u.building == building && u.end_slot + 1 == r.slot)
                    {
                        Some(u) => u.end_slot = r.slot,
                        None => out.push(Unjammed { willie, building, start_slot: r.slot, end_slot: r.slot }),
                    }
                }
                _ => unexplained = true,
            }
        }
        other += unexplained as usize;
    }
    out.sort_by_key(|u| (u.start_slot, u.willie));
    (out, other)
}

/// Blocked links merged over consecutive slots.
fn merge_blocked(scene: &Scene, rows: &[(SlotRow, Vec<(Link, usize)>)]) -> Vec<BlockedLink> {
    let mut out: Vec<BlockedLink> = Vec::new();
    for (r, blocked) in rows {
        for &(link, building) in blocked {
            match out.iter_mut().rev().find(|b| b.link == link && b.building == building && b.end_slot + 1 == r.slot) {
                Some(b) => {
                    b.end_slot = r.slot;
                    b.end_s = scene.slot_time(r.slot);
                }
                None => out.push(BlockedLink {
                    link,
                    building,
                    start_slot: r.slot,
                    end_slot: r.slot,
                    start_s: r.time_s,
                    end_s: r.time_s,
                }),
            }
        }
    }
    out.sort_by_key(|b| b.start_slot);
    out
}
