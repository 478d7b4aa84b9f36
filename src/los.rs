//! Line of sight: the one model of blockage the planner, the verifier and the twin share. A THz
//! link is the segment between its two antennas, blocked when it crosses a building box
//! (parry3d's ray cast, solid boxes); a blocked link carries nothing. For planning, the
//! region at a UAV's altitude from which a building hides a ground point is a convex polygon
//! (its shadow), and so is a building's footprint grown by the body radius.

use nalgebra::{Vector2, Vector3};
use parry3d_f64::math::{Pose, Vector as GVec};
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::Cuboid;
use serde::Serialize;

use crate::scene::Building;

/// A link of the slot's geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "link")]
pub enum Link {
    ApUirs,
    UirsUe { ue: usize },
    UcjUe { ue: usize },
}

impl std::fmt::Display for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Link::ApUirs => write!(f, "AP→UIRS"),
            Link::UirsUe { ue } => write!(f, "UIRS→UE {ue}"),
            Link::UcjUe { ue } => write!(f, "UCJ→UE {ue}"),
        }
    }
}

/// Whether the segment a→b crosses the box grown by `grow` m in every direction (shrunk
/// where `grow` < 0; a box shrunk to nothing is crossed by nothing).
fn crosses(b: &Building, a: &Vector3<f64>, to: &Vector3<f64>, grow: f64) -> bool {
    let (centre, half) = b.centre_and_half();
    let half = half.add_scalar(grow);
    if half.min() <= 0.0 {
        return false;
    }
    // A segment lies in its bounding box: one that misses the box is crossed by nothing
    // (the cheap test first; a city of 10 000 buildings is mostly far from any link).
    if (0..3).any(|i| a[i].max(to[i]) < centre[i] - half[i] || a[i].min(to[i]) > centre[i] + half[i]) {
        return false;
    }
    let d = to - a;
    let len = d.norm();
    if len == 0.0 {
        return b.contains(a, grow);
    }
    let pose = Pose::from_translation(GVec::new(centre.x, centre.y, centre.z));
    let ray = Ray::new(GVec::new(a.x, a.y, a.z), GVec::new(d.x / len, d.y / len, d.z / len));
    Cuboid::new(GVec::new(half.x, half.y, half.z)).cast_ray(&pose, &ray, len, true).is_some()
}

/// The first building that blocks the segment a→b, if any.
pub fn blocker(buildings: &[Building], a: &Vector3<f64>, b: &Vector3<f64>) -> Option<usize> {
    buildings.iter().position(|x| crosses(x, a, b, 0.0))
}

/// Pieces a segment is cut into when one end moves: the point at fraction t from the moving
/// end moves by at most (1 − t)·r, so each piece is grown (or shrunk) by its own largest move
/// rather than the whole segment by r (which would call a ground UE beside a wall hidden).
const MOVE_PIECES: usize = 16;

/// Whether a→b crosses the box for some (`sign` = 1) or every (`sign` = −1) move of `a` by
/// up to r: some piece crosses the box grown (shrunk) by that piece's largest move.
fn crosses_moved(x: &Building, a: &Vector3<f64>, b: &Vector3<f64>, r: f64, sign: f64) -> bool {
    if r <= 0.0 {
        return crosses(x, a, b, 0.0);
    }
    let d = b - a;
    (0..MOVE_PIECES).any(|i| {
        let (t0, t1) = (i as f64 / MOVE_PIECES as f64, (i + 1) as f64 / MOVE_PIECES as f64);
        crosses(x, &(a + d * t0), &(a + d * t1), sign * r * (1.0 - t0))
    })
}

/// The first building that blocks a→b for *some* move of `a` by up to `r`: where none does,
/// the link is clear for every such move.
pub fn blocker_near(buildings: &[Building], a: &Vector3<f64>, b: &Vector3<f64>, r: f64) -> Option<usize> {
    buildings.iter().position(|x| crosses_moved(x, a, b, r, 1.0))
}

/// The first building that blocks a→b for *every* move of `a` by up to `r` (a piece that
/// crosses the box shrunk by its largest move crosses the box wherever `a` goes).
pub fn blocker_robust(buildings: &[Building], a: &Vector3<f64>, b: &Vector3<f64>, r: f64) -> Option<usize> {
    buildings.iter().position(|x| crosses_moved(x, a, b, r, -1.0))
}

/// A convex polygon in the horizontal plane, as the half-planes nᵢ·p ≤ cᵢ whose intersection
/// it is (unbounded where they do not close it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Region {
    pub planes: Vec<(Vector2<f64>, f64)>,
}

impl Region {
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        self.planes.iter().all(|(n, c)| n.dot(p) <= *c)
    }

    /// The signed depth of `p` outside the region: the largest excess over its sides where it
    /// is outside (a lower bound on its distance), minus the distance to the nearest side
    /// where inside (exact). A region whose sides do not close it is unbounded: the same
    /// holds.
    pub fn signed_depth(&self, p: &Vector2<f64>) -> f64 {
        self.planes.iter().map(|(n, c)| (n.dot(p) - c) / n.norm()).fold(f64::NEG_INFINITY, f64::max)
    }

    /// The half-plane n·p ≥ c (the outside of one of the region's sides) that `p` lies
    /// deepest in, with its depth; every point of it is outside the region. None where `p`
    /// is inside.
    pub fn outside_at(&self, p: &Vector2<f64>) -> Option<((Vector2<f64>, f64), f64)> {
        self.planes
            .iter()
            .map(|&(n, c)| ((n, c), (n.dot(p) - c) / n.norm()))
            .filter(|(_, depth)| *depth > 0.0)
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Vertices of the region clipped to a square of half side `extent_m` about `centre`, in
    /// order (for drawing).
    pub fn outline(&self, centre: &Vector2<f64>, extent_m: f64) -> Vec<Vector2<f64>> {
        let e = extent_m;
        let mut poly = vec![
            centre + Vector2::new(-e, -e),
            centre + Vector2::new(e, -e),
            centre + Vector2::new(e, e),
            centre + Vector2::new(-e, e),
        ];
        for &(n, c) in &self.planes {
            let mut next = Vec::with_capacity(poly.len() + 1);
            for i in 0..poly.len() {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                let (fa, fb) = (n.dot(&a) - c, n.dot(&b) - c);
                if fa <= 0.0 {
                    next.push(a);
                }
                if (fa < 0.0) != (fb < 0.0) && fa != fb {
                    next.push(a + (b - a) * (fa / (fa - fb)));
                }
            }
            poly = next;
            if poly.is_empty() {
                break;
            }
        }
        poly
    }
}

/// The footprint of a building grown by `r`, where it reaches altitude `z` (with a body of
/// half height `half_height` about it): the region a body there may not enter. None where the
/// building is lower.
pub fn footprint(b: &Building, z: f64, half_height: f64, r: f64) -> Option<Region> {
    if b.max_m[2] < z - half_height || b.min_m[2] > z + half_height {
        return None;
    }
    let (x0, y0, x1, y1) = (b.min_m[0] - r, b.min_m[1] - r, b.max_m[0] + r, b.max_m[1] + r);
    Some(Region {
        planes: vec![
            (Vector2::new(-1.0, 0.0), -x0),
            (Vector2::new(1.0, 0.0), x1),
            (Vector2::new(0.0, -1.0), -y0),
            (Vector2::new(0.0, 1.0), y1),
        ],
    })
}

/// The shadow of building `b` seen from ground point `g` at altitude `z`: the points p at
/// that altitude whose segment to g crosses the box. None where it hides nothing there.
///
/// The segment from g (height g_z) to p (height z) is below the roof h while its horizontal
/// fraction t ≤ τ = (h − g_z)/(z − g_z) (all of it when τ ≥ 1), so p is shadowed when the
/// footprint F meets the horizontal segment g → g + τ(p − g): p lies in g + (1/τ)·S, S the
/// set of points whose segment from g meets F. S is the cone from g spanned by F, cut by the
/// sides of F that g sees; it is convex, and so is its scaling about g.
///
/// A box that does not reach down to g's height is taken as if it did: the region is then a
/// superset of the true shadow (what "stay outside" needs; [`Shadow::exact`] says which).
pub fn shadow(b: &Building, g: &Vector3<f64>, z: f64) -> Option<Shadow> {
    let h = b.max_m[2];
    if z <= g.z || h <= g.z {
        return None;
    }
    let tau = ((h - g.z) / (z - g.z)).min(1.0);
    let g2 = g.xy();
    let (x0, y0, x1, y1) = (b.min_m[0], b.min_m[1], b.max_m[0], b.max_m[1]);
    if g2.x >= x0 && g2.x <= x1 && g2.y >= y0 && g2.y <= y1 {
        return None; // under the building: refused when the scene is read
    }
    let mut planes = Vec::with_capacity(4);
    // The sides g sees (outward normal toward g), each moved away from g by the scaling:
    // beyond a side, n·p' ≤ n·(its line) with p' = g + τ(p − g).
    let sides = [
        (Vector2::new(0.0, -1.0), -y0),
        (Vector2::new(1.0, 0.0), x1),
        (Vector2::new(0.0, 1.0), y1),
        (Vector2::new(-1.0, 0.0), -x0),
    ];
    for (n, line) in sides {
        let offset = n.dot(&g2) - line;
        if offset > 0.0 {
            planes.push((n, n.dot(&g2) - offset / tau));
        }
    }
    // The cone from g spanned by the corners (within a half-plane, as g is outside F).
    let dirs =
        [Vector2::new(x0, y0) - g2, Vector2::new(x1, y0) - g2, Vector2::new(x1, y1) - g2, Vector2::new(x0, y1) - g2];
    let (mut right, mut left) = (dirs[0], dirs[0]);
    for d in dirs {
        if cross(right, d) < 0.0 {
            right = d;
        }
        if cross(left, d) > 0.0 {
            left = d;
        }
    }
    // Left of `right` and right of `left`.
    for n in [Vector2::new(right.y, -right.x), Vector2::new(-left.y, left.x)] {
        planes.push((n, n.dot(&g2)));
    }
    Some(Shadow { region: Region { planes }, exact: b.min_m[2] <= g.z })
}

/// A building's shadow at one altitude, and whether it is exact (else a superset).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Shadow {
    pub region: Region,
    pub exact: bool,
}

fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}
