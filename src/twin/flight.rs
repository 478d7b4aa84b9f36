//! Flying the plan: the UIRS and the UCJ as rapier3d rigid bodies (double precision), a
//! tracking controller with feed-forward that limits the commanded acceleration to a_max and
//! the speed to v_max, optional wind, and the flown state at every physics step.
//!
//! nalgebra is the model's type; glam (rapier's) appears only in this file's `World`.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rapier3d_f64::math::Vector as GVec;
use rapier3d_f64::prelude::*;
use serde::Serialize;

use crate::plan::Plan;
use crate::scene::{Craft, Scene, Uav, Wind};

use crate::model::wind::{TRACKING_DAMPING, TRACKING_OMEGA_RAD_S};
// The scene refuses physics steps coarser than MAX_PHYSICS_STEP_S; the controller tracks
// with ω·h ≤ 0.3.
const _: () = assert!(TRACKING_OMEGA_RAD_S * crate::scene::MAX_PHYSICS_STEP_S <= 0.3 + 1e-12);
const GRAVITY_MPS2: f64 = 9.81;

fn g(v: &Vector3<f64>) -> GVec {
    GVec::new(v.x, v.y, v.z)
}

fn n(v: GVec) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// The reference a UAV tracks: the flyable curve of the plan. The plan moves with constant
/// velocity v[n] through slot n (q[n+1] = q[n] + v[n]δt), which would need velocity jumps at
/// the slot instants; the reference instead ramps the velocity linearly from v[n−1] to v[n]
/// over [t_n − δt/2, t_n + δt/2], i.e. with constant acceleration (v[n] − v[n−1])/δt ≤ a_max
/// (E1). It passes through every slot's midpoint q[n] + v[n]δt/2 exactly and lies within
/// ‖v[n] − v[n−1]‖·δt/8 of q[n] at the slot instants.
#[derive(Debug, Clone)]
pub struct Reference {
    q: Vec<Vector3<f64>>,
    v: Vec<Vector3<f64>>,
    slot_s: f64,
    /// A re-plan's junction: up to its time the reference is the UAV's own motion then.
    anchor: Option<Anchor>,
}

/// Where and how a UAV moved when its plan changed in flight at `t_s`: up to then its
/// reference is the parabola through `q` with velocity `v` and acceleration `a` (the old
/// reference's over the last step), whose last step is the one the semi-implicit integrator
/// flew: the step into the new plan starts from the UAV's own state, with no error to
/// correct, and its feed-forward is the mean of the two references' accelerations.
#[derive(Debug, Clone, Copy)]
pub struct Anchor {
    pub t_s: f64,
    pub q: Vector3<f64>,
    pub v: Vector3<f64>,
    pub a: Vector3<f64>,
}

/// How far the flown reference passes from a planned waypoint at most
/// ([`Scene::waypoint_deviation_m`]).
pub fn waypoint_deviation_m(scene: &Scene) -> f64 {
    scene.waypoint_deviation_m()
}

impl Reference {
    pub fn new(q: Vec<Vector3<f64>>, v: Vec<Vector3<f64>>, slot_s: f64) -> Reference {
        Reference { q, v, slot_s, anchor: None }
    }

    /// The reference of a plan changed in flight at `anchor`: this one's slots are the
    /// mission's in force, the slot whose velocity ramp begins then set to pass there.
    pub fn anchored(self, anchor: Anchor) -> Reference {
        Reference { anchor: Some(anchor), ..self }
    }

    /// Position and velocity at time t.
    pub fn at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        if let Some(Anchor { t_s, q, v, a }) = self.anchor {
            if t <= t_s {
                let tau = t - t_s;
                return (q + v * tau + a * (0.5 * tau * tau), v + a * tau);
            }
        }
        let h = self.slot_s;
        let last = self.q.len() - 1;
        if t <= 0.5 * h {
            return (self.q[0] + self.v[0] * t, self.v[0]);
        }
        // The ramp that starts at slot n's midpoint.
        let n = (((t - 0.5 * h) / h).floor() as usize).min(last);
        let tau = t - (n as f64 + 0.5) * h;
        let mid = self.q[n] + self.v[n] * (0.5 * h);
        if n == last {
            return (mid + self.v[n] * tau, self.v[n]);
        }
        let a = (self.v[n + 1] - self.v[n]) / h;
        (mid + self.v[n] * tau + a * (0.5 * tau * tau), self.v[n] + a * tau)
    }

    /// The reference as the integrator sees it at step k of length `step`: the position at
    /// t_k, the mean velocity over the step that ended there and the acceleration that
    /// carries the semi-implicit Euler integrator exactly onto the next position (a second
    /// difference, so never more than the curve's own acceleration).
    pub fn discrete(&self, k: usize, step: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let t = k as f64 * step;
        let x0 = self.at(t).0;
        let x_next = self.at(t + step).0;
        let x_prev = if k == 0 { x0 - self.v[0] * step } else { self.at(t - step).0 };
        ((x0), (x0 - x_prev) / step, (x_next - 2.0 * x0 + x_prev) / (step * step))
    }
}

/// The flown state of one UAV at one physics step.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct State {
    pub q: [f64; 3],
    pub v: [f64; 3],
    /// Achieved acceleration over the step that ended here, from the velocity change.
    pub a: [f64; 3],
    /// The controller's commanded acceleration for the next step (within a_max).
    pub a_cmd: [f64; 3],
    pub tracking_error_m: f64,
    pub power_w: f64,
}

/// Everything flown, at every physics step (index 0 is t = 0).
#[derive(Debug, Clone, Serialize)]
pub struct Flight {
    pub step_s: f64,
    pub substeps: usize,
    pub time_s: Vec<f64>,
    pub uirs: Vec<State>,
    pub ucj: Vec<State>,
    /// Propulsion energy of both UAVs from the flown velocities, J.
    pub energy_j: f64,
}

impl Flight {
    pub fn states(&self, craft: Craft) -> &[State] {
        match craft {
            Craft::Uirs => &self.uirs,
            Craft::Ucj => &self.ucj,
        }
    }

    /// Both UAVs' mean propulsion power over [t0, t1], each physics step's power held over
    /// its step as `energy_j` counts it, `hover_w` before the mission and the last step's
    /// after it.
    pub fn mean_power(&self, hover_w: f64, t0: f64, t1: f64) -> f64 {
        let h = self.step_s;
        let last = self.time_s.len() - 1;
        let mut energy = hover_w * (t1.min(0.0) - t0).max(0.0);
        let from = t0.max(0.0);
        let mut k = ((from / h).floor().max(0.0) as usize).min(last);
        while k <= last && (k as f64) * h < t1 {
            let end = if k == last { t1 } else { ((k + 1) as f64 * h).min(t1) };
            energy += (self.uirs[k].power_w + self.ucj[k].power_w) * (end - (k as f64 * h).max(from)).max(0.0);
            k += 1;
        }
        energy / (t1 - t0)
    }

    /// Index of the physics step at slot instant n·δt.
    pub fn slot_index(&self, slot: usize) -> usize {
        (slot * self.substeps).min(self.time_s.len() - 1)
    }
}

/// The controller: PD on position and velocity error plus the reference's acceleration,
/// then the acceleration clipped to a_max and the next velocity kept within v_max.
pub fn command(
    uav: &Uav,
    q: &Vector3<f64>,
    v: &Vector3<f64>,
    reference: (Vector3<f64>, Vector3<f64>, Vector3<f64>),
    h: f64,
) -> Vector3<f64> {
    let (q_ref, v_ref, a_ref) = reference;
    let kp = TRACKING_OMEGA_RAD_S * TRACKING_OMEGA_RAD_S;
    let kd = 2.0 * TRACKING_DAMPING * TRACKING_OMEGA_RAD_S;
    let mut a = a_ref + (q_ref - q) * kp + (v_ref - v) * kd;
    // Speed: the velocity after the step stays inside the v_max ball. Since the current
    // velocity is inside it too, scaling the acceleration down keeps it inside (convexity).
    let v_next = v + a * h;
    let limit = uav.v_max_mps * (1.0 - 1e-9);
    if v_next.norm() > limit {
        a = (v_next * (limit / v_next.norm()) - v) / h;
    }
    let a_lim = uav.a_max_mps2 * (1.0 - 1e-9);
    if a.norm() > a_lim {
        a *= a_lim / a.norm();
    }
    a
}

/// Seeded gusts: per axis, x ← x·e^{−h/τ} + σ√(1 − e^{−2h/τ})·N(0, 1).
struct Gusts {
    wind: Wind,
    state: Vector3<f64>,
    rng: ChaCha8Rng,
}

impl Gusts {
    fn new(wind: Wind, seed: u64) -> Gusts {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(0x77696e64); // "wind"
        Gusts { wind, state: Vector3::zeros(), rng }
    }

    fn advance(&mut self, h: f64) -> Vector3<f64> {
        let rho = (-h / self.wind.gust_time_constant_s).exp();
        let kick = (1.0 - rho * rho).sqrt();
        let sd = [self.wind.gust_std_mps, self.wind.gust_std_mps, self.wind.gust_std_mps / 3.0];
        for (i, s) in sd.iter().enumerate() {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            self.state[i] = self.state[i] * rho + s * kick * z;
        }
        Vector3::from(self.wind.mean_mps) + self.state
    }
}

/// What a UAV touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Touched {
    Ground,
    /// An index into the scene's buildings.
    Building(usize),
    OtherUav,
}

/// A contact rapier reported between a UAV and something else: it started (or stopped) at
/// physics step `step`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Contact {
    pub step: usize,
    pub uav: Craft,
    pub touched: Touched,
    pub started: bool,
}

/// Collects rapier's collision events (rapier calls it from the step; hence the lock).
#[derive(Default)]
struct ContactCollector {
    events: std::sync::Mutex<Vec<CollisionEvent>>,
}

impl EventHandler for ContactCollector {
    fn handle_collision_event(
        &self,
        _: &RigidBodySet,
        _: &ColliderSet,
        event: CollisionEvent,
        _: Option<&ContactPair>,
    ) {
        if let Ok(mut e) = self.events.lock() {
            e.push(event);
        }
    }
    fn handle_contact_force_event(&self, _: Real, _: &RigidBodySet, _: &ColliderSet, _: &ContactPair, _: Real) {}
    fn handle_soft_body_tear_event(&self, _: &SoftBodySet, _: &SoftBodyTearEvent) {}
}

/// The physics world: two bodies, the ground and the buildings.
pub struct World {
    pub physics: PhysicsWorld,
    pub bodies: [RigidBodyHandle; 2],
    pub uav_colliders: [ColliderHandle; 2],
    pub ground: ColliderHandle,
    pub buildings: Vec<ColliderHandle>,
}

impl World {
    pub fn new(scene: &Scene, step_s: f64) -> World {
        let mut physics = PhysicsWorld::new();
        physics.gravity = GVec::new(0.0, 0.0, -GRAVITY_MPS2);
        physics.integration_parameters.dt = step_s;
        // One solver iteration makes rapier's integrator plain semi-implicit Euler
        // (v += a·h, then x += v·h), which the controller's feed-forward inverts exactly;
        // with its default substeps x would advance by v·h + (s+1)/(2s)·a·h². Contacts only
        // ever mean a violation here, so their resolution quality does not matter.
        physics.integration_parameters.num_solver_iterations = 1;
        let mut handles = Vec::new();
        for craft in Craft::BOTH {
            let uav = scene.uav(craft);
            let body =
                RigidBodyBuilder::dynamic().translation(g(&uav.start)).lock_rotations().ccd_enabled(true).build();
            let handle = physics.bodies.insert(body);
            // A cylinder about the vertical axis (parry's cylinders stand along y).
            let collider = ColliderBuilder::cylinder(0.5 * uav.body_height_m, uav.body_radius_m)
                .rotation(GVec::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0))
                .mass(uav.mass_kg)
                .active_events(ActiveEvents::COLLISION_EVENTS)
                .build();
            let ch = physics.colliders.insert_with_parent(collider, handle, &mut physics.bodies);
            handles.push((handle, ch));
        }
        let ground =
            physics.colliders.insert(ColliderBuilder::halfspace(nalgebra::Unit::new_unchecked(GVec::Z)).build());
        let buildings = scene
            .buildings
            .iter()
            .map(|b| {
                let (centre, half) = b.centre_and_half();
                physics
                    .colliders
                    .insert(ColliderBuilder::cuboid(half.x, half.y, half.z).translation(g(&centre)).build())
            })
            .collect();
        World {
            physics,
            bodies: [handles[0].0, handles[1].0],
            uav_colliders: [handles[0].1, handles[1].1],
            ground,
            buildings,
        }
    }

    /// Names the two colliders of a rapier event from a UAV's side (None if no UAV is in it).
    fn classify(&self, event: &CollisionEvent, step: usize) -> Option<Contact> {
        let (a, b) = (event.collider1(), event.collider2());
        let i = self.uav_colliders.iter().position(|&h| h == a || h == b)?;
        let other = if self.uav_colliders[i] == a { b } else { a };
        let touched = if other == self.ground {
            Touched::Ground
        } else if let Some(k) = self.buildings.iter().position(|&h| h == other) {
            Touched::Building(k)
        } else {
            Touched::OtherUav
        };
        Some(Contact { step, uav: Craft::BOTH[i], touched, started: event.started() })
    }

    pub fn state(&self, i: usize) -> (Vector3<f64>, Vector3<f64>) {
        let b = &self.physics.bodies[self.bodies[i]];
        (n(b.translation()), n(b.linvel()))
    }
}

/// Both UAVs' references along `slots` (UIRS, UCJ).
pub fn references(scene: &Scene, slots: &[crate::plan::Slot]) -> [Reference; 2] {
    Craft::BOTH.map(|c| {
        Reference::new(
            slots.iter().map(|s| s.position(c)).collect(),
            slots.iter().map(|s| s.velocity(c)).collect(),
            scene.slot_s,
        )
    })
}

/// Flies `plan` in `scene`. Returns the flight and the contacts rapier reported.
pub fn fly(scene: &Scene, plan: &Plan) -> (Flight, Vec<Contact>) {
    fly_steered(scene, references(scene, &plan.slots), &mut |_, _, _| None)
}

/// Each UAV's state at one physics step, as the autopilot sees it before its command: its
/// position and its velocity (the mean over the step that ended there).
pub type Measured = [(Vector3<f64>, Vector3<f64>); 2];

/// What a closed loop is asked at every physics step: given the step, the UAVs' state and
/// the flight so far (up to the step before), the new references if they change there.
pub type Steer<'a> = dyn FnMut(usize, &Measured, &Flight) -> Option<[Reference; 2]> + 'a;

/// Flies `refs`, asking `steer` at every physics step before the commands whether the
/// references change there (a closed loop's re-plans).
pub fn fly_steered(scene: &Scene, mut refs: [Reference; 2], steer: &mut Steer<'_>) -> (Flight, Vec<Contact>) {
    let substeps = scene.simulation.physics_substeps;
    let h = scene.slot_s / substeps as f64;
    let total = scene.slots * substeps;
    let mut world = World::new(scene, h);
    for (i, r) in refs.iter().enumerate() {
        let v0 = r.discrete(0, h).1;
        world.physics.bodies[world.bodies[i]].set_linvel(g(&v0), true);
    }
    let mut gusts = scene.simulation.wind.map(|w| Gusts::new(w, scene.simulation.seed));
    let collector = ContactCollector::default();
    let mut contacts = Vec::new();
    let mut flight = Flight {
        step_s: h,
        substeps,
        time_s: Vec::with_capacity(total + 1),
        uirs: Vec::new(),
        ucj: Vec::new(),
        energy_j: 0.0,
    };
    let mut last_v = [world.state(0).1, world.state(1).1];
    let design_mean = scene.design_mean_wind();
    for k in 0..=total {
        let t = k as f64 * h;
        let wind = gusts.as_mut().map(|g| g.advance(h));
        if let Some(new) = steer(k, &[world.state(0), world.state(1)], &flight) {
            refs = new;
        }
        let mut a_cmd = [Vector3::zeros(); 2];
        for (i, craft) in Craft::BOTH.into_iter().enumerate() {
            let uav = scene.uav(craft);
            let (q, v) = world.state(i);
            let reference = refs[i].discrete(k, h);
            a_cmd[i] = command(uav, &q, &v, reference, h);
            let achieved = if k == 0 { Vector3::zeros() } else { (v - last_v[i]) / h };
            last_v[i] = v;
            // The paper's P at the airspeed, in the wind as it blows at this step.
            let power = uav.propulsion.power((v - wind.unwrap_or_else(Vector3::zeros)).norm());
            let state = State {
                q: q.into(),
                v: v.into(),
                a: achieved.into(),
                a_cmd: a_cmd[i].into(),
                tracking_error_m: (q - reference.0).norm(),
                power_w: power,
            };
            if k < total {
                flight.energy_j += power * h;
            }
            match craft {
                Craft::Uirs => flight.uirs.push(state),
                Craft::Ucj => flight.ucj.push(state),
            }
        }
        flight.time_s.push(t);
        if k == total {
            break;
        }
        for (i, craft) in Craft::BOTH.into_iter().enumerate() {
            let uav = scene.uav(craft);
            let body = &mut world.physics.bodies[world.bodies[i]];
            let v = n(body.linvel());
            // Thrust balances gravity, delivers the commanded (kinematic, ≤ a_max) acceleration
            // and cancels the drag −k·(v − w̄) at the plan's design mean wind w̄ (zero in still
            // air; the autopilot's wind estimate), within the vehicle's own authority; drag
            // acts on the airspeed, so only the wind's departure from w̄ is a disturbance.
            let drag = scene.simulation.wind.map_or(0.0, |w| w.drag_per_s);
            let mut thrust = a_cmd[i] + (v - design_mean) * drag;
            let authority = scene.thrust_authority_mps2(craft);
            if thrust.norm() > authority {
                thrust *= authority / thrust.norm();
            }
            let mut force = (thrust + Vector3::new(0.0, 0.0, GRAVITY_MPS2)) * uav.mass_kg;
            if let Some(w) = wind {
                force += (w - v) * (drag * uav.mass_kg);
            }
            body.reset_forces(true);
            body.add_force(g(&force), true);
        }
        world.physics.step_with_events(&(), &collector);
        if let Ok(mut events) = collector.events.lock() {
            contacts.extend(events.drain(..).filter_map(|e| world.classify(&e, k + 1)));
        }
    }
    (flight, contacts)
}
