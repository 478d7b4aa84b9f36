//! The independent verifier: recomputes every constraint of (P) and the objective from a plan
//! alone, with the true formulas (no approximation of the planner's), and reports the worst
//! violation of each, relative to the constraint's own scale.

use serde::Serialize;

use crate::links::{taken_leakage, Judging, SlotAverage, SlotGains};
use crate::los::Link;
use crate::model::WillieLink;
use crate::plan::{slot_path, Plan, Slot};
use crate::scene::{Craft, Scene};
use crate::settings::{CovertOver, Covertness, SolverSettings};

/// Relative violation above which `verify` fails.
pub const TOLERANCE: f64 = 1e-6;

/// The worst violation of one constraint.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    pub name: &'static str,
    /// What the constraint says, and the scale the violation is relative to.
    pub meaning: &'static str,
    /// max(0, worst violation) / scale.
    pub worst_relative: f64,
    /// The slot where it is worst, if any slot violates.
    pub slot: Option<usize>,
    /// Whether it counts toward `passed` (a check listed for information does not).
    pub required: bool,
    /// What is wrong at the worst slot, where the check can say more (the link, the
    /// building).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
}

/// One line: the check, its worst relative violation and slot, what it means, and the detail.
impl std::fmt::Display for Check {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let slot = self.slot.map_or("-".into(), |s| s.to_string());
        write!(f, "{}: {:.3e} relative at slot {slot} ({})", self.name, self.worst_relative, self.meaning)?;
        match &self.detail {
            Some(d) => write!(f, ": {d}"),
            None => Ok(()),
        }
    }
}

/// Every check, in the order of the paper's constraints.
#[derive(Debug, Clone, Serialize)]
pub struct Verification {
    pub checks: Vec<Check>,
    pub passed: bool,
}

impl Verification {
    /// The largest violation of a required check.
    pub fn worst_relative(&self) -> f64 {
        self.checks.iter().filter(|c| c.required).map(|c| c.worst_relative).fold(0.0, f64::max)
    }

    /// The table `verify` prints: each check's worst relative violation, its slot and its
    /// meaning, flagged where it fails, and the verdict.
    pub fn to_text(&self) -> String {
        let mut t = format!("{:<32} {:>12}  {:>5}  meaning\n", "constraint", "worst (rel.)", "slot");
        for c in &self.checks {
            let flag = match (c.worst_relative > TOLERANCE, c.required) {
                (true, true) => "  VIOLATED",
                (true, false) => "  (exceeded; not required)",
                _ => "",
            };
            let slot = c.slot.map_or("-".to_string(), |s| s.to_string());
            t += &format!("{:<32} {:>12.3e}  {:>5}  {}{flag}\n", c.name, c.worst_relative, slot, c.meaning);
            if let (Some(d), true) = (&c.detail, c.worst_relative > TOLERANCE) {
                t += &format!("{:<32} {:>12}  {:>5}  {d}\n", "", "", "");
            }
        }
        t += if self.passed { "all constraints hold\n" } else { "plan violates constraints\n" };
        t
    }

    /// The required checks that fail.
    pub fn failures(&self) -> impl Iterator<Item = &Check> {
        self.checks.iter().filter(|c| c.required && c.worst_relative > TOLERANCE)
    }
}

struct Collector {
    checks: Vec<Check>,
}

impl Collector {
    /// Records `violations[n]` (already divided by the scale) under `name`.
    fn add(&mut self, name: &'static str, meaning: &'static str, violations: impl IntoIterator<Item = f64>) {
        self.record(name, meaning, violations, true);
    }

    /// Records a check for information only: it does not decide `passed`.
    fn note(&mut self, name: &'static str, meaning: &'static str, violations: impl IntoIterator<Item = f64>) {
        self.record(name, meaning, violations, false);
    }

    fn record(
        &mut self,
        name: &'static str,
        meaning: &'static str,
        violations: impl IntoIterator<Item = f64>,
        required: bool,
    ) {
        self.detailed(name, meaning, violations.into_iter().map(|v| (v, None)), required);
    }

    /// Records `(violation, what is wrong)` per slot; the worst slot's words go with it.
    fn detailed(
        &mut self,
        name: &'static str,
        meaning: &'static str,
        violations: impl IntoIterator<Item = (f64, Option<String>)>,
        required: bool,
    ) {
        let mut worst = (0.0, None, None);
        for (i, (v, detail)) in violations.into_iter().enumerate() {
            // NaN counts as the worst possible violation.
            let v = if v.is_nan() { f64::INFINITY } else { v };
            if v > worst.0 {
                worst = (v, Some(i), detail);
            }
        }
        self.checks.push(Check { name, meaning, worst_relative: worst.0, slot: worst.1, required, detail: worst.2 });
    }
}

fn flight(
    c: &mut Collector,
    scene: &Scene,
    slots: &[Slot],
    craft: Craft,
    pos: fn(&Slot) -> [f64; 3],
    vel: fn(&Slot) -> [f64; 3],
    names: [&'static str; 6],
) {
    let uav = scene.uav(craft);
    let n = slots.len();
    let q: Vec<nalgebra::Vector3<f64>> = slots.iter().map(|s| pos(s).into()).collect();
    let v: Vec<nalgebra::Vector3<f64>> = slots.iter().map(|s| vel(s).into()).collect();
    let scale_pos = uav.v_max_mps * scene.slot_s;
    c.add(
        names[0],
        "q[1] = q[N] = start (a leg's: q[1] where it starts, q[N] where the mission ends); metres / (v_max·δt)",
        (0..n).map(|i| match i {
            0 => (q[i] - uav.start).norm() / scale_pos,
            _ if i == n - 1 => (q[i] - scene.end_point(craft)).norm() / scale_pos,
            _ => 0.0,
        }),
    );
    // The zone at every waypoint and where the last slot ends (q[N] = q[N−1] + v[N−1]δt,
    // which the twin flies to).
    c.add(
        names[1],
        "inside the permitted zone at every waypoint and the mission's end; metres / R_o",
        (0..n).map(|i| {
            let out = |p: &nalgebra::Vector3<f64>| {
                (scene.horizontal_distance_from_ap(p) - scene.zone_radius_m) / scene.zone_radius_m
            };
            if i + 1 == n {
                out(&q[i]).max(out(&(q[i] + v[i] * scene.slot_s)))
            } else {
                out(&q[i])
            }
        }),
    );
    c.add(
        names[2],
        "q[n+1] = q[n] + v[n]δt; metres / (v_max·δt)",
        (0..n).map(|i| if i + 1 < n { (q[i + 1] - q[i] - v[i] * scene.slot_s).norm() / scale_pos } else { 0.0 }),
    );
    // The plan's limits: v_max and a_max less the reserve the design wind asks (none in still air).
    let v_max = uav.plan_v_max_mps();
    c.add(
        names[3],
        "‖v[n]‖ ≤ v_max (less the wind's reserve); relative to it",
        v.iter().map(|x| (x.norm() - v_max) / v_max),
    );
    let dv = uav.plan_a_max_mps2() * scene.slot_s;
    c.add(
        names[4],
        "‖v[n+1] − v[n]‖ ≤ a_max·δt (E1; a_max less the wind's reserve; a leg's first from the velocity it flies in at); relative to a_max·δt",
        (0..n).map(|i| {
            let into = match (i, &scene.leg) {
                (0, Some(_)) => ((v[0] - scene.velocity_before(craft)).norm() - dv) / dv,
                _ => 0.0,
            };
            into.max(if i + 1 < n { ((v[i + 1] - v[i]).norm() - dv) / dv } else { 0.0 })
        }),
    );
    c.add(
        names[5],
        "fixed altitude: z = H and no vertical velocity; metres / (v_max·δt)",
        (0..n).map(|i| (q[i].z - uav.start.z).abs().max(v[i].z.abs() * scene.slot_s) / scale_pos),
    );
}

/// Whether the covertness of each slot is also checked over its motion (C7s): the slot's
/// phases held while both UAVs move along the plan's path, the gains averaged at `samples`
/// positions ([`crate::plan::slot_path`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OverSlot {
    /// Not checked (the planner's acceptance rule: its margin holds the slot's reach, so C7r
    /// implies it).
    Skip,
    /// Required: the plan was made covert over its slots.
    Required { samples: usize },
    /// Listed, not required: the plan was made covert at its waypoints only.
    Listed { samples: usize },
}

/// C5 of one slot: 0 where its phases are L finite numbers in [0, 2π], ∞ where not.
fn phase_violation(scene: &Scene, s: &Slot) -> f64 {
    if scene.irs.is_on_grid(&s.irs_phases) {
        phase_box_violation(scene, s)
    } else {
        f64::INFINITY
    }
}

/// C5 but the grid: L finite phases in [0, 2π] (a surface sets a phase off its grid to the
/// nearest on it, so the twin can fly them).
fn phase_box_violation(scene: &Scene, s: &Slot) -> f64 {
    let ok = s.irs_phases.len() == scene.irs.elements()
        && s.irs_phases.iter().all(|p| p.is_finite() && (0.0..=std::f64::consts::TAU).contains(p));
    if ok {
        0.0
    } else {
        f64::INFINITY
    }
}

/// C6 of one slot: how far p_a and p̂_j lie outside [0, max], relative to their maxima.
fn power_violations(scene: &Scene, s: &Slot) -> [f64; 2] {
    let pw = &scene.power;
    [(s.p_a - pw.p_a_max_w).max(-s.p_a) / pw.p_a_max_w, (s.p_j_hat - pw.p_j_max_w).max(-s.p_j_hat) / pw.p_j_max_w]
}

/// Whether one slot's phases and powers pass C5 (but its grid, which the flown surface
/// applies) and C6 as `verify` judges them (one pass mark: the twin flies a slot as valid
/// exactly when this holds). NaN fails.
pub fn slot_boxes_hold(scene: &Scene, s: &Slot) -> bool {
    phase_box_violation(scene, s) <= TOLERANCE && power_violations(scene, s).iter().all(|v| *v <= TOLERANCE)
}

/// Checks every constraint of the slots (not the objective) as the planner judges them
/// ([`Judging::planned`]): the planner's acceptance rule.
pub fn check_slots(scene: &Scene, solver: &SolverSettings, slots: &[Slot]) -> Verification {
    check_slots_with(scene, slots, Judging::planned(scene, solver), OverSlot::Skip)
}

/// [`check_slots`] with covertness judged as `judging` says: under the L² bound both C7
/// with the exact array factor and C7~ must hold; an exact-covertness plan is held to C7
/// (and C7~ is listed, not required). With a margin, covertness is also held at its worst
/// over that displacement of both UAVs (C7r); `over_slot` adds the slot average (C7s).
pub fn check_slots_with(scene: &Scene, slots: &[Slot], judging: Judging, over_slot: OverSlot) -> Verification {
    let Judging { covertness, margin_m, .. } = judging;
    let mut c = Collector { checks: Vec::new() };
    let k = scene.ues.len();
    let l = scene.irs.elements();
    c.add(
        "slot count",
        "one slot per δt of the mission",
        [if slots.len() == scene.slots { 0.0 } else { f64::INFINITY }],
    );
    flight(
        &mut c,
        scene,
        slots,
        Craft::Uirs,
        |s| s.q_r,
        |s| s.v_r,
        [
            "C1 UIRS start/end",
            "C1 UIRS zone",
            "C1 UIRS dynamics",
            "C1 UIRS speed",
            "C1 UIRS acceleration",
            "C1 UIRS altitude",
        ],
    );
    flight(
        &mut c,
        scene,
        slots,
        Craft::Ucj,
        |s| s.q_j,
        |s| s.v_j,
        [
            "C2 UCJ start/end",
            "C2 UCJ zone",
            "C2 UCJ dynamics",
            "C2 UCJ speed",
            "C2 UCJ acceleration",
            "C2 UCJ altitude",
        ],
    );
    c.add(
        "C3 safety distance",
        "‖q_r − q_j‖ ≥ D_s; relative to D_s",
        slots
            .iter()
            .map(|s| (scene.safety_distance_m - (s.q_r() - s.q_j()).norm()) / scene.safety_distance_m.max(1e-9)),
    );
    c.add(
        "C4/E7 one UE per slot",
        "a valid UE index in every slot",
        slots.iter().map(|s| if s.ue < k { 0.0 } else { f64::INFINITY }),
    );
    c.add(
        "C5 IRS phases",
        "L finite phases in [0, 2π], on the surface's grid where it has one",
        slots.iter().map(|s| phase_violation(scene, s)),
    );
    let pw = &scene.power;
    c.add(
        "C6 p_a range",
        "0 ≤ p_a ≤ p_a^max; relative to p_a^max",
        slots.iter().map(|s| power_violations(scene, s)[0]),
    );
    c.add(
        "C6 p̂_j range",
        "0 ≤ p̂_j ≤ p_j^max; relative to p_j^max",
        slots.iter().map(|s| power_violations(scene, s)[1]),
    );
    let total: f64 = slots.iter().map(|s| s.p_a + s.p_j_hat).sum();
    c.add("C6 total power", "Σ(p_a + p̂_j) ≤ p_tot; relative to p_tot", [(total - pw.p_total_w) / pw.p_total_w]);

    // Covertness: every Willie's ζ* ≥ 1 − ε, with the plan's phases (exact array factor) and
    // with the planner's L² bound (C7~). Violations are relative to ε.
    // One set of gains per judgeable slot (a valid Bob and L phases) serves every check below.
    let judgeable = |s: &Slot| s.ue < k && s.irs_phases.len() == l;
    // Over the slot's mean, the bounds from each slot's planned path (the planner's).
    let gains: Vec<Option<SlotGains>> = slots
        .iter()
        .enumerate()
        .map(|(n, s)| judgeable(s).then(|| crate::plan::slot_gains(scene, slots, n, &s.irs_phases, judging)))
        .collect();
    let shortfall = |s: &Slot, f: &dyn Fn(usize) -> f64| {
        scene.willies(s.ue).map(|m| (1.0 - scene.epsilon - f(m)) / scene.epsilon).fold(0.0, f64::max)
    };
    let (mut exact, mut bound, mut robust) =
        (Vec::with_capacity(slots.len()), Vec::with_capacity(slots.len()), Vec::with_capacity(slots.len()));
    for (s, gains) in slots.iter().zip(&gains) {
        let Some(gains) = gains else {
            exact.push(f64::INFINITY);
            bound.push(f64::INFINITY);
            robust.push(f64::INFINITY);
            continue;
        };
        exact.push(shortfall(s, &|m| gains.willie_exact(scene, m, s.p_a, s.p_j_hat).zeta_star()));
        bound.push(shortfall(s, &|m| gains.willie_bound(scene, m, s.p_a, s.p_j_hat).zeta_star()));
        // The gains were judged with this margin: their worst case is the one C7r takes.
        if let Some(w) = &gains.worst {
            robust.push(shortfall(s, &|m| {
                let leak = taken_leakage(scene, covertness, w.array[m]);
                WillieLink {
                    signal_w: s.p_a * w.cascaded[m] * leak,
                    jam_peak_w: s.p_j_hat * w.jam[m],
                    noise_w: scene.radio.noise_w,
                }
                .zeta_star()
            }));
        }
    }
    c.add(
        "C7 covertness (exact array)",
        "min_m ζ* ≥ 1 − ε with the plan's phases at the waypoint; relative to ε",
        exact,
    );
    match covertness {
        Covertness::Bound => c.add(
            "C7~ covertness (L² bound)",
            "min_m ζ* ≥ 1 − ε with |e_mᴴΦe_a|² ≤ L² at the waypoint; relative to ε",
            bound,
        ),
        Covertness::Exact => c.note(
            "C7~ covertness (L² bound)",
            "not required: the plan was made for exact covertness (C7); relative to ε",
            bound,
        ),
    }
    if margin_m > 0.0 {
        let what = if judging.spread.is_some() {
            "min_m ζ* ≥ 1 − ε of the planner's bounds on the slot's mean gains (the path losses from how the slot's positions spread, line of sight and the array factor at their worst within the slot's reach); relative to ε"
        } else {
            "min_m ζ* ≥ 1 − ε at the worst displacement of both UAVs within the margin about the waypoint; relative to ε"
        };
        c.add("C7r covertness (position margin)", what, robust);
    }
    if let OverSlot::Required { samples } | OverSlot::Listed { samples } = over_slot {
        let averaged = slots.iter().enumerate().map(|(n, s)| {
            if !judgeable(s) {
                return f64::INFINITY;
            }
            let avg = SlotAverage::over(
                scene,
                &s.irs_phases,
                s.ue,
                &slot_path(scene.velocities_before(), slots, n, scene.slot_s, samples),
            );
            shortfall(s, &|m| avg.willie(scene, m, s.p_a, s.p_j_hat, covertness).zeta_star())
        });
        let name = "C7s covertness (slot average)";
        if over_slot == (OverSlot::Required { samples }) {
            c.add(name, "min_m ζ* ≥ 1 − ε of the slot's mean received powers, both UAVs on the plan's path through the slot, its phases held, in the plan's covertness form; relative to ε", averaged);
        } else {
            c.note(name, "not required: the plan was made covert at its waypoints only (solver.covert_over = \"waypoint\"), not safe in flight; relative to ε", averaged);
        }
    }
    sight(&mut c, scene, slots, &gains);
    let passed = c.checks.iter().all(|x| !x.required || x.worst_relative <= TOLERANCE);
    Verification { checks: c.checks, passed }
}

/// Line of sight (beyond the paper, for scenes with buildings): both bodies outside every
/// building at each waypoint and each chord's midpoint; every slot that transmits uses clear
/// AP→UIRS and UIRS→Bob links; every Willie that hears the UIRS in such a slot is jammed.
/// Each names the slot, the link and the building.
fn sight(c: &mut Collector, scene: &Scene, slots: &[Slot], gains: &[Option<SlotGains>]) {
    let b = &scene.buildings;
    // The body as the twin flies it: a cylinder of the UAV's radius and height.
    let inside = |q: &nalgebra::Vector3<f64>, craft: Craft| -> Option<(f64, usize)> {
        let uav = scene.uav(craft);
        b.iter()
            .enumerate()
            .filter_map(|(i, x)| {
                let f = crate::los::footprint(x, q.z, 0.5 * uav.body_height_m, uav.body_radius_m)?;
                let depth = f.planes.iter().map(|(n, c)| (c - n.dot(&q.xy())) / n.norm()).fold(f64::INFINITY, f64::min);
                (depth >= 0.0).then(|| (depth.max(f64::MIN_POSITIVE) / uav.body_radius_m.max(1e-9), i))
            })
            .max_by(|a, b| a.0.total_cmp(&b.0))
    };
    c.detailed(
        "LOS bodies outside buildings",
        "each body clear of every building at each waypoint and chord midpoint; metres inside / body radius",
        (0..slots.len()).map(|n| {
            let mut worst = (0.0, None);
            for craft in Craft::BOTH {
                let here = slots[n].position(craft);
                let mid = slots.get(n + 1).map(|next| (here + next.position(craft)) * 0.5);
                for q in std::iter::once(here).chain(mid) {
                    if let Some((depth, i)) = inside(&q, craft) {
                        if depth > worst.0 {
                            worst = (depth, Some(format!("the {} in buildings[{i}]", craft.name().to_uppercase())));
                        }
                    }
                }
            }
            worst
        }),
        true,
    );
    let blocker_of = |g: &SlotGains, link: Link| g.blocked.iter().find(|(l, _)| *l == link).map(|(_, i)| *i);
    c.detailed(
        "LOS Bob's link",
        "a slot that transmits (p_a > 0) has AP→UIRS and UIRS→Bob clear; 1 per blocked slot",
        slots.iter().zip(gains).map(|(s, g)| {
            let Some(g) = g.as_ref().filter(|_| s.p_a > 0.0) else { return (0.0, None) };
            let blocked =
                [Link::ApUirs, Link::UirsUe { ue: s.ue }].into_iter().find_map(|l| blocker_of(g, l).map(|i| (l, i)));
            blocked.map_or((0.0, None), |(l, i)| {
                (1.0, Some(format!("{l} blocked by buildings[{i}] while p_a = {:.3e} W", s.p_a)))
            })
        }),
        true,
    );
    c.detailed(
        "LOS Willies jammed",
        "every Willie that hears the UIRS in a slot that transmits gets jamming; 1 per unjammed Willie",
        slots.iter().zip(gains).map(|(s, g)| {
            let Some(g) = g.as_ref().filter(|_| s.p_a > 0.0) else { return (0.0, None) };
            let unjammed: Vec<usize> =
                scene.willies(s.ue).filter(|&m| g.cascaded[m] > 0.0 && g.jam[m] == 0.0).collect();
            match unjammed.first() {
                None => (0.0, None),
                Some(&m) => {
                    let i = blocker_of(g, Link::UcjUe { ue: m }).unwrap_or(usize::MAX);
                    let who = scene.listener_name(m);
                    (
                        unjammed.len() as f64,
                        Some(format!("UCJ→{who} blocked by buildings[{i}] while UIRS→{who} is clear")),
                    )
                }
            }
        }),
        true,
    );
}

/// Checks a plan: every constraint, and that its stated metrics are the true ones.
pub fn verify(scene: &Scene, plan: &Plan) -> Verification {
    let samples = scene.simulation.slot_samples;
    let over_slot = match plan.solver.covert_over {
        CovertOver::SlotMean | CovertOver::Slot => OverSlot::Required { samples },
        CovertOver::Waypoint => OverSlot::Listed { samples },
    };
    let mut v = check_slots_with(scene, &plan.slots, Judging::of(&plan.solver), over_slot);
    let truth = plan.evaluate(scene);
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(f64::MIN_POSITIVE);
    let mut c = Collector { checks: std::mem::take(&mut v.checks) };
    c.add(
        "objective mAEE",
        "the plan's mAEE equals the recomputed one; relative",
        [rel(plan.metrics.maee, truth.maee)],
    );
    c.add(
        "objective mACT",
        "the plan's mACT equals the recomputed one; relative",
        [rel(plan.metrics.mact_bps, truth.mact_bps)],
    );
    c.add(
        "objective APC",
        "the plan's APC equals the recomputed one; relative",
        [rel(plan.metrics.apc_w, truth.apc_w)],
    );
    c.add("epsilon", "the plan was made for the scene's ε", [rel(plan.epsilon, scene.epsilon)]);
    let passed = c.checks.iter().all(|x| !x.required || x.worst_relative <= TOLERANCE);
    Verification { checks: c.checks, passed }
}

/// Why a plan does not fit a scene: `verify` and the twin judge no such plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Misfit {
    #[error("the plan records no scene fingerprint (made by an older version?): plan it again")]
    NoFingerprint,
    /// Planned for another scene: its name, and each plan input that differs as (field, the
    /// plan's value, the scene's), `None` where one side lacks the field.
    #[error("it was planned for another scene (`{scene}`): {}", list_differences(.differ))]
    OtherScene { scene: String, differ: Vec<(String, Option<serde_json::Value>, Option<serde_json::Value>)> },
    #[error("{plan} slots, the scene has {scene}")]
    SlotCount { plan: usize, scene: usize },
    #[error("slot length {plan} s, the scene's is {scene} s")]
    SlotLength { plan: f64, scene: f64 },
    #[error("metrics.worst_ue = {ue} is not one of the scene's {ues} UEs")]
    WorstUe { ue: usize, ues: usize },
    #[error("slot {slot} schedules UE {ue}, the scene has {ues} UEs")]
    SlotUe { slot: usize, ue: usize, ues: usize },
    #[error("slot {slot} has {phases} IRS phases, the scene's IRS has {elements} elements")]
    Phases { slot: usize, phases: usize, elements: usize },
    #[error("slot {slot} holds a non-finite value")]
    NotFinite { slot: usize },
    /// A value no constraint could excuse: the twin cannot fly it, even when violations are
    /// allowed (a UAV 10¹⁰ m out overflows the physics).
    #[error("slot {slot} holds a position, speed, power or phase far outside the scene (beyond {reach_m:.0} m, {speed_mps:.0} m/s or {power_w:.3e} W)")]
    FarOutside { slot: usize, reach_m: f64, speed_mps: f64, power_w: f64 },
}

fn list_differences(differ: &[(String, Option<serde_json::Value>, Option<serde_json::Value>)]) -> String {
    if differ.is_empty() {
        return "the fingerprint differs".into();
    }
    let show = |v: &Option<serde_json::Value>| v.as_ref().map_or("absent".to_string(), |v| v.to_string());
    let list: Vec<String> = differ
        .iter()
        .take(8)
        .map(|(k, plan, scene)| format!("{k} (plan: {}, scene: {})", show(plan), show(scene)))
        .collect();
    let more = if differ.len() > 8 { format!(" and {} more", differ.len() - 8) } else { String::new() };
    format!("{}{more}", list.join("; "))
}

/// Whether `plan` was made for `scene` and has its shape: the scene fingerprint (naming the
/// fields that differ), the slot length and count, valid UEs, L phases and finite numbers in
/// every slot. `verify` and the twin refuse a plan that does not fit before checking it.
pub fn fits(scene: &Scene, plan: &Plan) -> Result<(), Misfit> {
    if plan.scene_fingerprint.is_empty() {
        return Err(Misfit::NoFingerprint);
    }
    if plan.scene_fingerprint != scene.fingerprint() {
        let mine = scene.plan_inputs();
        let differ = mine
            .keys()
            .chain(plan.scene_inputs.keys())
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .filter(|k| mine.get(*k) != plan.scene_inputs.get(*k))
            .map(|k| (k.clone(), plan.scene_inputs.get(k).cloned(), mine.get(k).cloned()))
            .collect();
        return Err(Misfit::OtherScene { scene: plan.scene.clone(), differ });
    }
    if plan.slots.len() != scene.slots {
        return Err(Misfit::SlotCount { plan: plan.slots.len(), scene: scene.slots });
    }
    if (plan.slot_s - scene.slot_s).abs() > 1e-12 * scene.slot_s {
        return Err(Misfit::SlotLength { plan: plan.slot_s, scene: scene.slot_s });
    }
    let ues = scene.ues.len();
    if plan.metrics.worst_ue >= ues {
        return Err(Misfit::WorstUe { ue: plan.metrics.worst_ue, ues });
    }
    let elements = scene.irs.elements();
    let reach_m = 10.0 * (scene.zone_radius_m + scene.ap.abs().max()) + 1e3;
    let speed_mps = 100.0 * scene.uirs.v_max_mps.max(scene.ucj.v_max_mps);
    let power_w = 1e3 * scene.power.p_total_w;
    for (slot, s) in plan.slots.iter().enumerate() {
        if s.ue >= ues {
            return Err(Misfit::SlotUe { slot, ue: s.ue, ues });
        }
        if s.irs_phases.len() != elements {
            return Err(Misfit::Phases { slot, phases: s.irs_phases.len(), elements });
        }
        let finite = s.q_r.iter().chain(&s.q_j).chain(&s.v_r).chain(&s.v_j).chain(&s.irs_phases).all(|x| x.is_finite())
            && s.p_a.is_finite()
            && s.p_j_hat.is_finite();
        if !finite {
            return Err(Misfit::NotFinite { slot });
        }
        let far = s.q_r.iter().chain(&s.q_j).any(|x| x.abs() > reach_m);
        let quick = s.v_r.iter().chain(&s.v_j).any(|x| x.abs() > speed_mps);
        let loud = s.p_a.abs().max(s.p_j_hat.abs()) > power_w;
        if far || quick || loud || s.irs_phases.iter().any(|x| x.abs() > 1e3) {
            return Err(Misfit::FarOutside { slot, reach_m, speed_mps, power_w });
        }
    }
    Ok(())
}
