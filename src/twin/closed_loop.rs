//! The closed loop: the twin re-plans the rest of the mission in flight, from the UAVs' actual
//! state, every `every_s` of simulated time and whenever a UAV strays `tracking_m` from its
//! reference; the flight goes on along the new plan.
//!
//! A re-plan happens where a slot's velocity ramp begins (its midpoint, t_m + δt/2): the state
//! there (q₀, v₀) gives the leg's first slot, s = m + 1, at q₀ + v₀δt/2, and the velocity the
//! UAV flies into it at. The state is the UAVs' own where one is off its reference by more
//! than the plan's tracking allowance, else the reference's ([`Origin`]). The leg is a scene
//! of its own ([`Leg`]): slots s..N, its ends pinned, E1 from v₀, the power budget less what
//! the slots before spent, and the objective the whole mission's, each UE's share from the
//! slots before as flown (Bob's rate over the flown window, the propulsion the flight spent;
//! the slot still in its window as planned). The planner runs the scheme's blocks on it from
//! the plan in force (brought onto the state, [`crate::planner::starts::warm`]); what it
//! returns is verified on the leg before it is flown. A re-plan that fails or does not verify is reported and the plan in force flown
//! on. Everything is decided in simulated time, so a seed gives one flight however long the
//! re-plans take to compute.

use nalgebra::Vector3;
use serde::Serialize;

use super::events;
use super::flight::{self, Anchor, Contact, Flight, Measured, Reference};
use crate::plan::{slot_figures, Plan, Slot};
pub use crate::scene::Replanning;
use crate::scene::{Craft, Leg, Scene};

/// The least simulated time between two re-plans the tracking error triggers (a UAV that a
/// re-plan cannot bring back would otherwise re-plan at every slot).
pub const TRACKING_GAP_S: f64 = 1.0;

/// The fewest slots a leg plans (its start, one free slot, its end).
pub const MIN_LEG_SLOTS: usize = 3;

/// Why a re-plan happened.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Why {
    /// `every_s` passed.
    Period,
    /// A UAV was `error_m` from its reference.
    Tracking { error_m: f64 },
    /// The scene's event `index` takes effect at the re-plan's first slot (or has since the
    /// last re-plan).
    Event { index: usize },
}

/// Which state a re-plan starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    /// The UAVs' own (one was off its reference by more than the plan's tracking allowance).
    Measured,
    /// Their references' (the autopilot held them within the allowance).
    Reference,
}

/// One re-plan in the report.
#[derive(Debug, Clone, Serialize)]
pub struct Replan {
    /// Simulated time it was made at (the state it starts from), s.
    pub at_s: f64,
    /// The first slot it plans.
    pub first_slot: usize,
    pub why: Why,
    pub origin: Origin,
    /// Wall time of the planner and the verifier, s.
    pub compute_s: f64,
    /// The mission's mAEE it expects: the slots before it as flown, then its own.
    pub maee_expected: Option<f64>,
    /// Why it was not flown (the planner's or the verifier's words); the plan in force was.
    pub refused: Option<String>,
    /// Its path from its first slot, UIRS then UCJ (empty where refused).
    pub path: [Vec<[f64; 3]>; 2],
}

/// What a closed-loop flight adds to the flight.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    pub replanning: Replanning,
    pub replans: Vec<Replan>,
    /// The mission's slots as in force when each was flown.
    pub slots: Vec<Slot>,
    /// Each slot's Bob's rate as the plan that flew it counts it, bit/s.
    pub rate_planned: Vec<f64>,
}

/// The leg of `scene` from slot `first` with the UAVs at `starts` flying in at `v_before`:
/// `counted` holds each slot before as (Bob, rate, power), `spent` the power budget
/// (Σ p_a + p̂_j) they used. Its listeners are those there at slot `first`
/// ([`events::cast_at`]); it returns each of its UEs' index in the mission beside it.
pub fn leg_scene(
    scene: &Scene,
    first: usize,
    counted: &[(usize, f64, f64)],
    spent_w: f64,
    starts: [Vector3<f64>; 2],
    v_before: [Vector3<f64>; 2],
) -> (Scene, Vec<usize>) {
    let (mut leg, ues) = events::cast_at(scene, first);
    let k = ues.len();
    let (mut efficiency_before, mut rate_before, mut power_before) = (vec![0.0; k], vec![0.0; k], 0.0);
    for &(ue, rate, power) in &counted[..first] {
        if let Some(j) = ues.iter().position(|&m| m == ue) {
            efficiency_before[j] += rate / power;
            rate_before[j] += rate;
        }
        power_before += power;
    }
    leg.slots = scene.slots - first;
    leg.duration_s = leg.slots as f64 * scene.slot_s;
    leg.uirs.start = starts[0];
    leg.ucj.start = starts[1];
    leg.power.p_total_w = (scene.power.p_total_w - spent_w).max(0.0);
    leg.leg = Some(Leg {
        first_slot: first,
        mission_slots: scene.slots,
        end: [scene.uirs.start, scene.ucj.start],
        v_before,
        efficiency_before,
        rate_before,
        power_before,
    });
    (leg, ues)
}

/// Flies `plan` in closed loop. Returns the flight, its contacts and what the loop did.
pub fn fly(scene: &Scene, plan: &Plan, replanning: Replanning) -> (Flight, Vec<Contact>, ClosedLoop) {
    let substeps = scene.simulation.physics_substeps;
    let h = scene.slot_s / substeps as f64;
    let mut loop_ = Loop {
        scene,
        plan,
        replanning,
        slots: plan.slots.clone(),
        counted: slot_figures(scene, plan.solver.objective_over, &plan.slots),
        refs: flight::references(scene, &plan.slots),
        flown: Vec::new(),
        replans: Vec::new(),
        next_due_s: replanning.every_s,
        straying_m: None,
        last_tracking_s: f64::NEG_INFINITY,
        events_met: 0,
        judged: super::flown_scene(scene),
    };
    let (flight, contacts) = flight::fly_steered(scene, loop_.refs.clone(), &mut |k, measured, flight| {
        loop_.steer(k, k as f64 * h, measured, flight)
    });
    let closed = ClosedLoop {
        replanning,
        replans: loop_.replans,
        rate_planned: loop_.counted.iter().map(|c| c.1).collect(),
        slots: loop_.slots,
    };
    (flight, contacts, closed)
}

struct Loop<'a> {
    scene: &'a Scene,
    plan: &'a Plan,
    replanning: Replanning,
    /// The mission's slots in force, and each one's (Bob, rate, power) as its plan counts it.
    slots: Vec<Slot>,
    counted: Vec<(usize, f64, f64)>,
    /// The same of each slot flown to its window's end, as flown.
    flown: Vec<(usize, f64, f64)>,
    refs: [Reference; 2],
    replans: Vec<Replan>,
    next_due_s: f64,
    /// The largest tracking error past the threshold since the last re-plan.
    straying_m: Option<f64>,
    last_tracking_s: f64,
    /// The scene's events (in time order) the re-plans so far have met.
    events_met: usize,
    /// The scene the twin judges slots in ([`super::flown_scene`]): the flown rates' surface.
    judged: Scene,
}

impl Loop<'_> {
    /// At physics step `k` (time `t`): re-plans where it is due, and returns the new
    /// references where one is flown.
    fn steer(&mut self, k: usize, t: f64, measured: &Measured, flight: &Flight) -> Option<[Reference; 2]> {
        let scene = self.scene;
        let error = (0..2).map(|i| (measured[i].0 - self.refs[i].at(t).0).norm()).fold(0.0, f64::max);
        if error > self.replanning.tracking_m {
            self.straying_m = Some(self.straying_m.map_or(error, |e: f64| e.max(error)));
        }
        // Only where a slot's velocity ramp begins (its midpoint), and with a leg to plan.
        let substeps = scene.simulation.physics_substeps;
        let m = k / substeps;
        if k != m * substeps + substeps / 2 || m + 1 + MIN_LEG_SLOTS > scene.slots {
            return None;
        }
        // An event that takes effect by the leg's first slot comes first: the slots from
        // then on must be planned for who is there.
        let due = scene.events[self.events_met..].iter().take_while(|e| events::from_slot(scene, e.at_s) <= m + 1);
        let events_due = due.count();
        let why = match self.straying_m {
            _ if events_due > 0 => Why::Event { index: self.events_met + events_due - 1 },
            Some(error_m) if t - self.last_tracking_s >= TRACKING_GAP_S - 1e-9 => Why::Tracking { error_m },
            _ if t >= self.next_due_s - 1e-9 => Why::Period,
            _ => return None,
        };
        self.events_met += events_due;
        while self.next_due_s <= t + 1e-9 {
            self.next_due_s += self.replanning.every_s;
        }
        if matches!(why, Why::Tracking { .. }) {
            self.last_tracking_s = t;
        }
        self.straying_m = None;
        self.count_flown(m, flight);
        self.replan(k, m, error, measured, why)
    }

    /// Counts slots up to m − 1 (whose windows the flight has passed) as flown: Bob's mean
    /// rate over the flown window and both UAVs' propulsion there, as the report counts them,
    /// so that a re-plan shares out what the mission has really delivered and spent.
    fn count_flown(&mut self, m: usize, flight: &Flight) {
        let scene = self.scene;
        let over = self.plan.solver.objective_over;
        for n in self.flown.len()..m {
            let s = &self.slots[n];
            let rate = if events::absent(scene, n).contains(&s.ue) {
                0.0
            } else {
                let judged = &self.judged;
                super::link::flown_average(judged, s, flight, n).mean_rate_lower_bound(judged, s.p_a, s.p_j_hat)
            };
            self.flown.push((s.ue, rate, super::flown_power(scene, over, flight, n)));
        }
    }

    /// Re-plans slots m + 1.. from the state at physics step `k`, where slot m's ramp begins
    /// and the UAVs are at most `error` off their references.
    fn replan(&mut self, k: usize, m: usize, error: f64, measured: &Measured, why: Why) -> Option<[Reference; 2]> {
        let scene = self.scene;
        let clock = std::time::Instant::now();
        let first = m + 1;
        let dt = scene.slot_s;
        let h = dt / scene.simulation.physics_substeps as f64;
        let t0 = k as f64 * h;
        // From where the UAVs are where either is off its reference by more than the plan
        // allows for (its tracking allowance); else from the reference's state, which the
        // autopilot holds them to: moving the reference onto a UAV would take away the
        // feedback that holds it against the wind's push, and a gust stronger than the
        // reserve would then carry it past a_max.
        let origin = if error > scene.tracking_allowance_m() { Origin::Measured } else { Origin::Reference };
        // The state on the plan's altitude, level (the plan is flat), with the velocity at
        // that instant: the body's is the mean over the step that ended there, half that
        // step's acceleration (the old reference's, which the command followed) behind.
        let anchors = [0, 1].map(|i| {
            let a = self.refs[i].discrete(k.saturating_sub(1), h).2;
            let (q, v) = match origin {
                Origin::Measured => (measured[i].0, measured[i].1 + a * (0.5 * h)),
                Origin::Reference => self.refs[i].at(t0),
            };
            let z = scene.uav(Craft::BOTH[i]).start.z;
            let flat = |x: Vector3<f64>| Vector3::new(x.x, x.y, 0.0);
            Anchor { t_s: t0, q: Vector3::new(q.x, q.y, z), v: flat(v), a: flat(a) }
        });
        let states = anchors.map(|a| (a.q, a.v));
        // Where slot m's ramp begins (t_m + δt/2; t0 up to half a physics step before it with
        // an odd substep count), and the leg's first waypoint half a slot on.
        let t_mid = (m as f64 + 0.5) * dt;
        let mids = states.map(|(q, v)| q + v * (t_mid - t0));
        let starts = [mids[0] + states[0].1 * (0.5 * dt), mids[1] + states[1].1 * (0.5 * dt)];
        let spent: f64 = self.slots[..first].iter().map(|s| s.p_a + s.p_j_hat).sum();
        // The slots before: as flown to their windows' ends, then slot m as planned.
        let before: Vec<(usize, f64, f64)> =
            self.flown.iter().chain(&self.counted[self.flown.len()..first]).copied().collect();
        let (leg, ues) = leg_scene(scene, first, &before, spent, starts, [states[0].1, states[1].1]);
        // The plan in force in the leg's UEs; a slot of a UE gone sends nothing.
        let in_force: Vec<Slot> = self.slots[first..]
            .iter()
            .map(|s| match ues.iter().position(|&m| m == s.ue) {
                Some(j) => Slot { ue: j, ..s.clone() },
                None => Slot { ue: 0, p_a: 0.0, ..s.clone() },
            })
            .collect();
        let planned = if leg.power.p_total_w <= 1e-9 * scene.power.p_total_w {
            Err("the slots before spent the whole power budget: nothing is left to plan".to_string())
        } else {
            crate::planner::replan(&leg, &self.plan.solver, self.plan.scheme, &in_force, &mut [])
                .map_err(|e| e.to_string())
        }
        .and_then(|p| {
            let failure = crate::verify::verify(&leg, &p).failures().next().map(ToString::to_string);
            match failure {
                None => Ok(p),
                Some(c) => Err(format!("the re-plan fails verify: {c}")),
            }
        });
        let mut record = Replan {
            at_s: t0,
            first_slot: first,
            why,
            origin,
            compute_s: 0.0,
            maee_expected: None,
            refused: None,
            path: [Vec::new(), Vec::new()],
        };
        let refs = match planned {
            Err(e) => {
                record.refused = Some(e);
                None
            }
            Ok(p) => {
                record.maee_expected = Some(p.metrics.maee);
                record.path = Craft::BOTH.map(|c| p.slots.iter().map(|s| s.position(c).into()).collect());
                // Back in the mission's UEs.
                let counted = slot_figures(&leg, p.solver.objective_over, &p.slots);
                self.counted.splice(first.., counted.into_iter().map(|(j, rate, power)| (ues[j], rate, power)));
                self.slots.splice(first.., p.slots.into_iter().map(|s| Slot { ue: ues[s.ue], ..s }));
                // Slot m's midpoint where the line through the state is then, at its velocity.
                let mut held = self.slots.clone();
                for (i, c) in Craft::BOTH.into_iter().enumerate() {
                    held[m].set_state(c, mids[i] - states[i].1 * (0.5 * dt), states[i].1);
                }
                let [r, j] = flight::references(scene, &held);
                let refs = [r.anchored(anchors[0]), j.anchored(anchors[1])];
                self.refs = refs.clone();
                Some(refs)
            }
        };
        record.compute_s = clock.elapsed().as_secs_f64();
        self.replans.push(record);
        refs
    }
}
