//! The physics of the paper as pure functions: one model used by the planner, the verifier
//! and the twin alike.

pub mod covert;
pub mod irs;
pub mod p676;
pub mod propulsion;
pub mod radiometer;
pub mod thz;
pub mod wind;

pub use covert::{BobLink, WillieLink};
pub use irs::Irs;
pub use propulsion::Propulsion;
pub use thz::{Atmosphere, Propagation};
pub use wind::Reserve;
