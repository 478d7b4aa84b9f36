//! One slot's links as flown: the plan's IRS phases at the flown UIRS position, the exact
//! array factor toward every UE, and no power on a link a building blocks.

use nalgebra::Vector3;
use serde::Serialize;

use super::collide::Obstacles;
use crate::links::SlotGains;
use crate::plan::Slot;
use crate::scene::Scene;

/// A link that a building blocks in a slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "link")]
pub enum Link {
    ApUirs,
    UirsUe { ue: usize },
    UcjUe { ue: usize },
}

/// Gains at the flown positions, with blocked links zeroed, and what blocked them.
pub fn flown_gains(scene: &Scene, slot: &Slot, q_r: &Vector3<f64>, q_j: &Vector3<f64>, obstacles: &Obstacles) -> (SlotGains, Vec<(Link, usize)>) {
    let mut gains = SlotGains::with_phases(scene, q_r, q_j, &slot.irs_phases);
    let mut blocked = Vec::new();
    if let Some(b) = obstacles.blocker(&scene.ap, q_r) {
        blocked.push((Link::ApUirs, b));
        gains.cascaded.iter_mut().for_each(|g| *g = 0.0);
    }
    for (k, q_k) in scene.ues.iter().enumerate() {
        if let Some(b) = obstacles.blocker(q_r, q_k) {
            blocked.push((Link::UirsUe { ue: k }, b));
            gains.cascaded[k] = 0.0;
        }
        if let Some(b) = obstacles.blocker(q_j, q_k) {
            blocked.push((Link::UcjUe { ue: k }, b));
            gains.jam[k] = 0.0;
        }
    }
    (gains, blocked)
}
