//! Safety checks with parry3d: the UAV–UAV distance against D_s and the bodies' clearance at
//! every physics step, the permitted zone, and rapier's contacts with the buildings and the
//! ground (line of sight is the one model of `crate::los`, in the links).
//! Every finding goes into a [`Violations`] collector that merges consecutive steps.

use nalgebra::Vector3;
use parry3d_f64::math::{Pose, Vector as GVec};
use parry3d_f64::query;
use parry3d_f64::shape::Cylinder;
use serde::Serialize;

use super::flight::{Contact, Flight, Touched};
use crate::scene::{Craft, Scene};

/// What went wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ViolationKind {
    /// Centre distance below the safety distance D_s.
    Separation,
    /// The two bodies touch (parry3d clearance ≤ 0).
    UavCollision,
    /// rapier reported a contact with a building.
    BuildingContact,
    /// rapier reported a contact with the ground.
    GroundContact,
    /// Outside the permitted zone.
    Zone,
    /// Achieved speed above v_max.
    Speed,
    /// Achieved acceleration above a_max.
    Acceleration,
    /// Farther from the plan's reference than [`tracking_limit_m`]: the twin no longer flies
    /// the plan it evaluates.
    Tracking,
}

/// Which UAVs a violation concerns: one of them, or both (their separation, their bodies).
/// Written as `uirs`, `ucj` or `both`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Uavs {
    Uirs,
    Ucj,
    Both,
}

impl From<Craft> for Uavs {
    fn from(c: Craft) -> Uavs {
        match c {
            Craft::Uirs => Uavs::Uirs,
            Craft::Ucj => Uavs::Ucj,
        }
    }
}

impl std::fmt::Display for Uavs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Uavs::Uirs => "uirs",
            Uavs::Ucj => "ucj",
            Uavs::Both => "both",
        })
    }
}

/// How far a UAV may stray from the plan's reference: a quarter of D_s. Beyond it the
/// planner's C3 margin no longer covers the flown path, and the flown links and radiometers
/// describe another plan than the one being judged.
pub fn tracking_limit_m(scene: &Scene) -> f64 {
    0.25 * scene.safety_distance_m
}

/// One violation over an interval of time.
#[derive(Debug, Clone, Serialize)]
pub struct Violation {
    pub kind: ViolationKind,
    pub uav: Uavs,
    pub start_s: f64,
    pub end_s: f64,
    /// The worst value seen (metres, m/s, m/s², as the kind says) and the limit it broke.
    pub worst: f64,
    pub limit: f64,
    pub detail: String,
}

/// Collects violations, merging a kind's consecutive steps into one interval.
#[derive(Debug, Default)]
pub struct Violations {
    pub list: Vec<Violation>,
    open: Vec<(ViolationKind, Uavs, usize, usize)>,
}

impl Violations {
    /// Records that at `time_s` (step `step`) `kind` holds with value `value`; `worse` says
    /// whether larger values are worse.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        kind: ViolationKind,
        uav: Uavs,
        step: usize,
        time_s: f64,
        value: f64,
        limit: f64,
        larger_is_worse: bool,
        detail: impl FnOnce() -> String,
    ) {
        if let Some(slot) = self.open.iter_mut().find(|o| o.0 == kind && o.1 == uav && o.3 + 1 == step) {
            slot.3 = step;
            let v = &mut self.list[slot.2];
            v.end_s = time_s;
            if (larger_is_worse && value > v.worst) || (!larger_is_worse && value < v.worst) {
                v.worst = value;
            }
            return;
        }
        self.open.retain(|o| !(o.0 == kind && o.1 == uav));
        self.open.push((kind, uav, self.list.len(), step));
        self.list.push(Violation { kind, uav, start_s: time_s, end_s: time_s, worst: value, limit, detail: detail() });
    }
}

/// Checks the flight step by step; `contacts` are rapier's events.
pub fn check_flight(scene: &Scene, flight: &Flight, contacts: &[Contact]) -> (Violations, FlightChecks) {
    let mut v = Violations::default();
    let cyl = |c: Craft| {
        let u = scene.uav(c);
        Cylinder::new(0.5 * u.body_height_m, u.body_radius_m)
    };
    let shapes = [cyl(Craft::Uirs), cyl(Craft::Ucj)];
    // parry's cylinders stand along y; the UAVs' along z.
    let upright = GVec::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0);
    let mut checks =
        FlightChecks { min_separation_m: f64::INFINITY, min_clearance_m: f64::INFINITY, ..FlightChecks::default() };
    for (k, &t) in flight.time_s.iter().enumerate() {
        let (r, j) = (&flight.uirs[k], &flight.ucj[k]);
        let (qr, qj) = (Vector3::from(r.q), Vector3::from(j.q));
        let separation = (qr - qj).norm();
        checks.min_separation_m = checks.min_separation_m.min(separation);
        // The verifier's own pass mark on every limit: a plan at exactly D_s (or the zone's
        // edge, v_max, a_max) passes both or neither.
        let tol = crate::verify::TOLERANCE;
        if separation < scene.safety_distance_m * (1.0 - tol) {
            v.record(ViolationKind::Separation, Uavs::Both, k, t, separation, scene.safety_distance_m, false, || {
                format!("UAVs {separation:.3} m apart, closer than D_s")
            });
        }
        let pr = Pose::new(GVec::new(qr.x, qr.y, qr.z), upright);
        let pj = Pose::new(GVec::new(qj.x, qj.y, qj.z), upright);
        let clearance = query::distance(&pr, &shapes[0], &pj, &shapes[1]).map(|d| d.distance).unwrap_or(separation);
        checks.min_clearance_m = checks.min_clearance_m.min(clearance);
        if clearance <= 0.0 {
            v.record(ViolationKind::UavCollision, Uavs::Both, k, t, clearance, 0.0, false, || {
                "the UAV bodies touch".into()
            });
        }
        for (craft, s) in [(Craft::Uirs, r), (Craft::Ucj, j)] {
            let uav = scene.uav(craft);
            let q = Vector3::from(s.q);
            let out = scene.horizontal_distance_from_ap(&q);
            if out > scene.zone_radius_m * (1.0 + tol) {
                v.record(ViolationKind::Zone, craft.into(), k, t, out, scene.zone_radius_m, true, || {
                    format!("{:.3} m from the AP", out)
                });
            }
            let speed = Vector3::from(s.v).norm();
            let accel = Vector3::from(s.a).norm();
            checks.max_speed_mps = checks.max_speed_mps.max(speed);
            checks.max_accel_mps2 = checks.max_accel_mps2.max(accel);
            checks.max_tracking_error_m = checks.max_tracking_error_m.max(s.tracking_error_m);
            if speed > uav.v_max_mps * (1.0 + tol) {
                v.record(ViolationKind::Speed, craft.into(), k, t, speed, uav.v_max_mps, true, || {
                    "flown speed above v_max".into()
                });
            }
            if accel > uav.a_max_mps2 * (1.0 + tol) {
                v.record(ViolationKind::Acceleration, craft.into(), k, t, accel, uav.a_max_mps2, true, || {
                    "flown acceleration above a_max".into()
                });
            }
            let limit = tracking_limit_m(scene);
            if s.tracking_error_m > limit {
                let e = s.tracking_error_m;
                v.record(ViolationKind::Tracking, craft.into(), k, t, e, limit, true, || {
                    format!("{e:.3} m off the plan's reference (limit D_s/4)")
                });
            }
        }
    }
    // rapier's contact events: intervals from Started to Stopped.
    let last = flight.time_s.len() - 1;
    for (i, c) in contacts.iter().enumerate().filter(|(_, c)| c.started) {
        let end = contacts[i + 1..]
            .iter()
            .find(|d| !d.started && d.uav == c.uav && d.touched == c.touched)
            .map_or(last, |d| d.step);
        let (kind, detail) = match c.touched {
            Touched::Ground => (ViolationKind::GroundContact, "contact with the ground".to_string()),
            Touched::Building(b) => (ViolationKind::BuildingContact, format!("contact with buildings[{b}]")),
            Touched::OtherUav => (ViolationKind::UavCollision, "contact between the UAVs".to_string()),
        };
        v.list.push(Violation {
            kind,
            uav: c.uav.into(),
            start_s: flight.time_s[c.step.min(last)],
            end_s: flight.time_s[end.min(last)],
            worst: 0.0,
            limit: 0.0,
            detail,
        });
    }
    v.list.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
    (v, checks)
}

/// Extremes of the flight.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct FlightChecks {
    pub min_separation_m: f64,
    pub min_clearance_m: f64,
    pub max_speed_mps: f64,
    pub max_accel_mps2: f64,
    pub max_tracking_error_m: f64,
}
