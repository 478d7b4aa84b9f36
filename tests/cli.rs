//! The `covert-twin` binary as a user runs it.

use std::path::Path;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_covert-twin"))
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn check_paper_scene_json() {
    let out = bin().args(["check", "--json"]).arg(root().join("scenes/paper.toml")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["slots"], 300);
    assert!((v["kappa_per_m"].as_f64().unwrap() - 3.2094e-4).abs() < 1e-8);
    assert!((v["wavelength_m"].as_f64().unwrap() - 1e-3).abs() < 1e-15);
    assert_eq!(v["irs_elements"], 30);
    assert!((v["hover_power_w"].as_f64().unwrap() - 168.486).abs() < 1e-9);
    let v_star = v["uavs"][0]["min_power_speed_mps"].as_f64().unwrap();
    assert!(v_star > 5.0 && v_star < 25.0);
    assert_eq!(v["links"].as_array().unwrap().len(), 5);
}

#[test]
fn check_prints_text() {
    let out = bin().arg("check").arg(root().join("scenes/urban.toml")).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("N = 300 slots"), "{text}");
}

#[test]
fn bad_scene_gives_one_line_error_and_nonzero_exit() {
    let path = root().join("tests/scenes/bad_epsilon_one.toml");
    let out = bin().arg("check").arg(&path).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("covertness.epsilon"));
    let missing = bin().args(["check", "/nonexistent/scene.toml"]).output().unwrap();
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/scene.toml"));
}
