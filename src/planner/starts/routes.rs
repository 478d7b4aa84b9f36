//! Routes at a UAV's altitude around the buildings that reach it: the shortest path through
//! the corners of their footprints (a visibility graph), and a time law along it within the
//! speed and acceleration limits.

use nalgebra::Vector2;

use crate::los;
use crate::planner::blocks::flight::SIGHT_MARGIN_M;
use crate::scene::{Craft, Scene};

/// Room a route keeps from a footprint beyond what the trajectory programs keep, so that the
/// tracked path, which cuts the route's corners a little, stays outside too.
const ROUTE_ROOM_M: f64 = 1.5;

/// The footprints a UAV must go around, as boxes [x0, x1] × [y0, y1].
pub struct Obstacles {
    boxes: Vec<[f64; 4]>,
    zone_centre: Vector2<f64>,
    zone_radius_m: f64,
}

impl Obstacles {
    pub fn of(scene: &Scene, craft: Craft) -> Obstacles {
        let uav = scene.uav(craft);
        let grow = uav.body_radius_m + scene.waypoint_deviation_m() + SIGHT_MARGIN_M + ROUTE_ROOM_M;
        let boxes = scene
            .buildings
            .iter()
            .filter(|b| los::footprint(b, uav.start.z, 0.5 * uav.body_height_m, grow).is_some())
            .map(|b| [b.min_m[0] - grow, b.max_m[0] + grow, b.min_m[1] - grow, b.max_m[1] + grow])
            .collect();
        Obstacles { boxes, zone_centre: scene.ap.xy(), zone_radius_m: scene.zone_radius_m }
    }

    /// Whether the segment a→b stays outside every box (and so every footprint).
    pub fn clear(&self, a: &Vector2<f64>, b: &Vector2<f64>) -> bool {
        self.boxes.iter().all(|x| !segment_meets_box(a, b, x))
    }

    fn inside_zone(&self, p: &Vector2<f64>) -> bool {
        (p - self.zone_centre).norm() <= self.zone_radius_m * (1.0 - 1e-6)
    }

    /// The shortest polyline from a to b that stays outside the boxes and inside the zone
    /// (through the boxes' corners, pushed out a little), or None where there is none.
    pub fn route(&self, a: &Vector2<f64>, b: &Vector2<f64>) -> Option<Vec<Vector2<f64>>> {
        if self.clear(a, b) {
            return Some(vec![*a, *b]);
        }
        let push = 0.5;
        let mut nodes = vec![*a, *b];
        for x in &self.boxes {
            for (cx, cy) in [
                (x[0] - push, x[2] - push),
                (x[1] + push, x[2] - push),
                (x[1] + push, x[3] + push),
                (x[0] - push, x[3] + push),
            ] {
                let c = Vector2::new(cx, cy);
                if self.inside_zone(&c) && self.boxes.iter().all(|y| !contains(y, &c)) {
                    nodes.push(c);
                }
            }
        }
        // Dijkstra from node 0 to node 1 over the clear segments (few nodes: a dense scan).
        let n = nodes.len();
        let mut dist = vec![f64::INFINITY; n];
        let mut prev = vec![usize::MAX; n];
        let mut done = vec![false; n];
        dist[0] = 0.0;
        while let Some(u) =
            (0..n).filter(|&i| !done[i] && dist[i].is_finite()).min_by(|&i, &j| dist[i].total_cmp(&dist[j]))
        {
            if u == 1 {
                break;
            }
            done[u] = true;
            for v in 0..n {
                if done[v] || v == u {
                    continue;
                }
                let d = dist[u] + (nodes[v] - nodes[u]).norm();
                if d < dist[v] && self.clear(&nodes[u], &nodes[v]) {
                    dist[v] = d;
                    prev[v] = u;
                }
            }
        }
        if !dist[1].is_finite() {
            return None;
        }
        let mut path = vec![nodes[1]];
        let mut at = 1;
        while at != 0 {
            at = prev[at];
            path.push(nodes[at]);
        }
        path.reverse();
        Some(path)
    }
}

fn contains(x: &[f64; 4], p: &Vector2<f64>) -> bool {
    p.x > x[0] && p.x < x[1] && p.y > x[2] && p.y < x[3]
}

/// Whether the segment a→b meets the open box (Liang–Barsky clipping).
fn segment_meets_box(a: &Vector2<f64>, b: &Vector2<f64>, x: &[f64; 4]) -> bool {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-d.x, a.x - x[0]), (d.x, x[1] - a.x), (-d.y, a.y - x[2]), (d.y, x[3] - a.y)] {
        if p == 0.0 {
            if q <= 0.0 {
                return false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 >= t1 {
                return false;
            }
        }
    }
    true
}

/// A polyline's length.
pub fn length(path: &[Vector2<f64>]) -> f64 {
    path.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// The point at arc length `s` along a polyline (its ends beyond it).
pub fn point_at(path: &[Vector2<f64>], s: f64) -> Vector2<f64> {
    let mut left = s.max(0.0);
    for w in path.windows(2) {
        let l = (w[1] - w[0]).norm();
        if left <= l && l > 0.0 {
            return w[0] + (w[1] - w[0]) * (left / l);
        }
        left -= l;
    }
    *path.last().expect("a route has points")
}

/// A leg's speed law: entry and exit speeds, the cruise speed at most, the acceleration.
#[derive(Debug, Clone, Copy)]
pub struct Law {
    pub v_in: f64,
    pub v_out: f64,
    pub v_max: f64,
    pub accel: f64,
}

impl Law {
    /// The shortest time to fly `length_m`: ramps at `accel` from the entry speed to the
    /// cruise speed and down to the exit speed (a triangle on short legs; a leg too short to
    /// ramp at all is flown at the mean of its ends' speeds).
    pub fn least_time(&self, length_m: f64) -> f64 {
        let Law { v_in, v_out, v_max, accel: a } = *self;
        if length_m <= 0.0 {
            return 0.0;
        }
        let ramps = (2.0 * v_max * v_max - v_in * v_in - v_out * v_out) / (2.0 * a);
        if ramps <= length_m {
            return (2.0 * v_max - v_in - v_out) / a + (length_m - ramps) / v_max;
        }
        let peak = (a * length_m + 0.5 * (v_in * v_in + v_out * v_out)).sqrt();
        if peak < v_in.max(v_out) {
            return 2.0 * length_m / (v_in + v_out).max(1e-9);
        }
        (2.0 * peak - v_in - v_out) / a
    }

    /// Arc length at time `t` of a leg of `length_m` flown in `duration_s` (at least
    /// [`Law::least_time`]): ramps at `accel` from the entry speed to a cruise speed and on to
    /// the exit speed, the cruise speed (found by bisection) such that the leg lasts exactly
    /// that long.
    pub fn arc_at(&self, length_m: f64, duration_s: f64, t: f64) -> f64 {
        if length_m <= 0.0 || duration_s <= 0.0 {
            return length_m.max(0.0);
        }
        let t = t.clamp(0.0, duration_s);
        let a = self.accel;
        // Distance covered in `duration_s` with cruise speed v (ramps shortened where they
        // would not fit).
        let profile = |v: f64| {
            let (t1, t2) = ((v - self.v_in).abs() / a, (v - self.v_out).abs() / a);
            let scale = if t1 + t2 > duration_s { duration_s / (t1 + t2) } else { 1.0 };
            (t1 * scale, t2 * scale, v)
        };
        let covered = |v: f64| {
            let (t1, t2, v) = profile(v);
            0.5 * (self.v_in + v) * t1 + v * (duration_s - t1 - t2) + 0.5 * (v + self.v_out) * t2
        };
        let (mut lo, mut hi) = (0.0, self.v_max.max(self.v_in).max(self.v_out));
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if covered(mid) < length_m {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (t1, t2, v) = profile(0.5 * (lo + hi));
        let s = if t < t1 {
            self.v_in * t + 0.5 * (v - self.v_in) / t1 * t * t
        } else if t <= duration_s - t2 {
            0.5 * (self.v_in + v) * t1 + v * (t - t1)
        } else {
            let u = duration_s - t;
            length_m - (self.v_out * u + 0.5 * (v - self.v_out) / t2.max(1e-12) * u * u)
        };
        s.clamp(0.0, length_m)
    }
}

/// How far inside a route's corner (toward the building it goes round) a UAV may swing on
/// its turn there, m: the room the routes keep beyond the programs' own.
pub const CORNER_DEVIATION_M: f64 = ROUTE_ROOM_M;

/// The speed at which a UAV turns from the segment along `into` onto the one along `out`
/// within `deviation_m` of the corner: on the arc tangent to both whose middle lies that far
/// inside the corner, v = √(a·r); at most `v_max`, 0 on a reversal or where a segment has no
/// length.
pub fn turn_speed(into: Vector2<f64>, out: Vector2<f64>, accel: f64, v_max: f64, deviation_m: f64) -> f64 {
    if into.norm() < 1e-9 || out.norm() < 1e-9 {
        return 0.0;
    }
    let cos_turn = (into.dot(&out) / (into.norm() * out.norm())).clamp(-1.0, 1.0);
    // cos(θ/2) of the deflection θ.
    let half = (0.5 * (1.0 + cos_turn)).sqrt();
    if half >= 1.0 - 1e-12 {
        return v_max;
    }
    let radius = deviation_m * half / (1.0 - half);
    (accel * radius).sqrt().min(v_max)
}

/// Lowers the speeds at points joined by segments of `lengths` (one fewer) so that none is
/// faster than braking or speeding up at `accel` from its neighbours allows: the first and
/// last points kept as they are where `keep_ends`.
fn within_accel(speeds: &mut [f64], lengths: &[f64], accel: f64, keep_ends: bool) {
    let n = speeds.len();
    let (first, last) = if keep_ends { (1, n - 1) } else { (0, n) };
    for i in first.max(1)..last {
        speeds[i] = speeds[i].min((speeds[i - 1].powi(2) + 2.0 * accel * lengths[i - 1]).sqrt());
    }
    for i in (first..last.min(n - 1)).rev() {
        speeds[i] = speeds[i].min((speeds[i + 1].powi(2) + 2.0 * accel * lengths[i]).sqrt());
    }
}

/// The speeds at which a UAV passes the stops joined by `legs` (each a route from one stop
/// to the next), at `end_speed` at the first and the last: each the speed its turn allows
/// within that stop's room (`rooms_m`, one per stop), at most `v_max`, and none faster than
/// braking or speeding up along the legs allows.
pub fn pass_speeds(legs: &[&[Vector2<f64>]], rooms_m: &[f64], accel: f64, v_max: f64, end_speed: f64) -> Vec<f64> {
    let n = legs.len() + 1;
    let mut speeds: Vec<f64> = (0..n)
        .map(|i| {
            if i == 0 || i + 1 == n {
                return end_speed;
            }
            // The last step into the stop and the first out of it.
            let (into, out) = (legs[i - 1], legs[i]);
            let (a, b) = (into.len(), out.len());
            turn_speed(into[a - 1] - into[a.saturating_sub(2)], out[b.min(2) - 1] - out[0], accel, v_max, rooms_m[i])
        })
        .collect();
    let lengths: Vec<f64> = legs.iter().map(|l| length(l)).collect();
    within_accel(&mut speeds, &lengths, accel, false);
    speeds
}

/// The legs of a tour that passes its stops without stopping, each stop turned within its
/// room ([`pass_speeds`]) and the ends at `law`'s full speed (the flight pins a start's
/// position, not its velocity): each leg's timing along its route.
pub fn pass_profiles(legs: &[&[Vector2<f64>]], rooms_m: &[f64], law: Law) -> Vec<Profile> {
    let speeds = pass_speeds(legs, rooms_m, law.accel, law.v_max, law.v_max);
    legs.iter()
        .enumerate()
        .map(|(i, r)| Profile::along(r, Law { v_in: speeds[i], v_out: speeds[i + 1], ..law }))
        .collect()
}

/// A leg's timing along its route: one law per segment, the route's own corners taken at
/// the speeds their turns allow ([`CORNER_DEVIATION_M`]), the leg's ends at its law's.
#[derive(Debug, Clone)]
pub struct Profile {
    /// Per segment of the route: its length and its law.
    segments: Vec<(f64, Law)>,
}

impl Profile {
    pub fn along(route: &[Vector2<f64>], law: Law) -> Profile {
        let steps: Vec<Vector2<f64>> = route.windows(2).map(|w| w[1] - w[0]).collect();
        let m = steps.len();
        let mut speeds: Vec<f64> = (0..=m)
            .map(|j| match j {
                0 => law.v_in,
                _ if j == m => law.v_out,
                _ => turn_speed(steps[j - 1], steps[j], law.accel, law.v_max, CORNER_DEVIATION_M),
            })
            .collect();
        // Corners no faster than braking or speeding up from their neighbours allows (the
        // leg's ends stay what the stops say).
        let lengths: Vec<f64> = steps.iter().map(|d| d.norm()).collect();
        within_accel(&mut speeds, &lengths, law.accel, true);
        Profile {
            segments: (0..m).map(|j| (steps[j].norm(), Law { v_in: speeds[j], v_out: speeds[j + 1], ..law })).collect(),
        }
    }

    /// The shortest time to fly the leg.
    pub fn least_time(&self) -> f64 {
        self.segments.iter().map(|(l, law)| law.least_time(*l)).sum()
    }

    /// Arc length at time `t` of the leg flown in `duration_s`: each segment's share of it in
    /// proportion to its least time, stretched within its law ([`Law::arc_at`]) where the
    /// leg is slower than its least time, flown faster in step where it is quicker.
    pub fn arc_at(&self, duration_s: f64, t: f64) -> f64 {
        let least = self.least_time();
        if least <= 0.0 {
            return self.segments.iter().map(|s| s.0).sum();
        }
        let scale = duration_s / least;
        let (mut t, mut done) = (t.max(0.0), 0.0);
        for (l, law) in &self.segments {
            let own = law.least_time(*l);
            let d = own * scale;
            if t <= d {
                return done + if scale >= 1.0 { law.arc_at(*l, d, t) } else { law.arc_at(*l, own, t / scale) };
            }
            t -= d;
            done += l;
        }
        done
    }
}
