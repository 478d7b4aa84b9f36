//! Digital twin for covert THz communication through a UAV-mounted IRS (UIRS) with a UAV
//! cooperative jammer (UCJ): the system of `uirs_thz_covert.tex`.
//!
//! Data flows one way: a [`scene::Scene`] is planned ([`planner`]) into a [`plan::Plan`],
//! which [`verify`] judges on its own, the twin flies, and the flight is reported and
//! recorded; each stage is a plain value that serialises.

pub mod conic;
pub mod io;
pub mod links;
pub mod los;
pub mod model;
pub mod pipeline;
pub mod plan;
pub mod planner;
pub mod progress;
#[cfg(feature = "record")]
pub mod record;
pub mod scene;
pub mod sdp;
pub mod settings;
pub mod summary;
pub mod sweep;
pub mod twin;
pub mod verify;
pub mod windows;

pub use scene::{Scene, SceneError};
