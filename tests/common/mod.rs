//! Shared by the integration tests: small scenes that plan and fly in well under a second.
#![allow(dead_code)]

use std::path::Path;

use covert_twin::Scene;

pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The paper scene shrunk to N = 40 slots of 0.25 s with circles a 10 s lap can fly
/// (14 m and 3 m), at covertness ε.
pub fn small_scene_text(epsilon: f64) -> String {
    std::fs::read_to_string(root().join("scenes/paper.toml"))
        .unwrap()
        .replace("duration_s = 30.0", "duration_s = 10.0")
        .replace("slot_s = 0.1 ", "slot_s = 0.25 ")
        .replace("start_m = [100.0, 0.0, 50.0]", "start_m = [14.0, 0.0, 50.0]")
        .replace("start_m = [80.0, 0.0, 50.0]", "start_m = [3.0, 0.0, 50.0]")
        .replace("p_total_w = 40.0", "p_total_w = 5.0")
        .replace("trials = 10000", "trials = 4000")
        .replace("epsilon = 0.01", &format!("epsilon = {epsilon}"))
}

pub fn small_scene(epsilon: f64) -> Scene {
    Scene::from_toml_str(&small_scene_text(epsilon), Path::new("small.toml")).unwrap()
}
