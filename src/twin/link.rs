//! One slot's links as flown: the plan's IRS phases at the flown UIRS position, the exact
//! array factor toward every UE, and no power on a link a building blocks (the one model of
//! [`crate::links`] and [`crate::los`]).

use nalgebra::Vector3;

use crate::links::{Judging, SlotGains};
use crate::plan::Slot;
use crate::scene::Scene;

/// Gains at the flown positions, with blocked links zeroed and listed.
/// Covertness as the plan was judged by (`judging`, from the plan's own settings).
pub fn flown_gains(scene: &Scene, slot: &Slot, q_r: &Vector3<f64>, q_j: &Vector3<f64>, judging: Judging) -> SlotGains {
    SlotGains::with_phases(scene, q_r, q_j, &slot.irs_phases, judging)
}
