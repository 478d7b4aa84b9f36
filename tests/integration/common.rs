//! Shared by the integration tests: small scenes that plan and fly in well under a second.
#![allow(dead_code)]

use std::path::Path;

use covert_twin::settings::SolverSettings;
use covert_twin::Scene;

pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The tests' small scene (`tests/fixtures/small.toml`: N = 40 slots of 0.25 s, circles a
/// 10 s lap can fly) at covertness ε.
pub fn small_scene_text(epsilon: f64) -> String {
    let text = std::fs::read_to_string(root().join("tests/fixtures/small.toml")).unwrap();
    assert!(
        text.contains("\nepsilon = 0.01\n"),
        "tests/fixtures/small.toml must give epsilon = 0.01 on a line of its own"
    );
    text.replace("\nepsilon = 0.01\n", &format!("\nepsilon = {epsilon}\n"))
}

/// The small scene and its `[solver]`.
pub fn small_scene(epsilon: f64) -> (Scene, SolverSettings) {
    Scene::from_toml_str(&small_scene_text(epsilon), Path::new("small.toml")).unwrap()
}

/// A plan of `scene` made as if in free space (its buildings removed) and stamped as the
/// city scene's own, for flying a free-space plan in the city.
pub fn free_space_plan(
    scene: &Scene,
    solver: &SolverSettings,
    scheme: covert_twin::plan::Scheme,
) -> covert_twin::plan::Plan {
    let mut free = scene.clone();
    free.buildings.clear();
    let mut p = covert_twin::planner::plan(&free, solver, scheme, &mut []).unwrap();
    p.scene_fingerprint = scene.fingerprint();
    p.scene_inputs = scene.plan_inputs();
    p
}
