//! The planning stage: the paper's BSCA (Algorithm 4) over user scheduling (P1), power (P2),
//! IRS phases (P3: closed form, or the SDR of Algorithm 1 with `beam = "sdr"`), the UCJ
//! trajectory (P4) and the UIRS trajectory (P5), producing a [`crate::plan::Plan`].
//!
//! Rooms, lowest first (`.ci/rooms` holds the order and `.ci/check-rooms` enforces it):
//! - [`error`], [`covert_cap`], [`penalty`], [`drift`]: what every block shares; [`coarse`]:
//!   the coarser grids a plan goes through;
//! - [`sca`]: the one acceptance rule and the one SCA/trust-region loop;
//! - [`blocks`]: one file per sub-problem behind the [`blocks::Block`] trait, with the flight
//!   constraints the trajectory programs share;
//! - [`starts`]: the initial points (circles, hover, tours);
//! - [`moves`]: moves that are not local (the detour to a window), blocks made of a start's
//!   parts;
//! - [`bsca`]: the outer loop, which owns acceptance, stopping and history and reports to
//!   [`Observer`]s.

pub mod blocks;
pub mod bsca;
pub mod coarse;
pub mod covert_cap;
pub mod drift;
pub mod error;
pub mod moves;
pub mod penalty;
pub mod sca;
pub mod starts;

pub use bsca::{plan, replan, Event, Observer};
pub use error::PlanError;
