//! The integration tests, one crate (one link of rapier, clarabel and Rerun for all of
//! them), a module per area. `cargo test --release --test integration AREA::` runs one area.

mod common;

mod city;
mod cli;
mod closed_loop;
mod events;
mod joint;
mod margin;
mod model;
mod plan_format;
mod planner;
mod properties;
mod record;
mod sca;
mod scene_validation;
mod schedule_power;
mod sdp;
mod sdr;
mod surface;
mod sweep;
mod twin;
mod windows;
