//! Every malformed scene of `tests/scenes/malformed.toml` (edits of the paper scene) is
//! refused with a one-line error that names the file and the field and says what is wrong.

use std::path::Path;

use serde::Deserialize;

use covert_twin::Scene;

#[derive(Deserialize)]
struct Cases {
    case: Vec<Case>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    expect: Vec<String>,
    #[serde(default)]
    edit: Vec<Edit>,
    #[serde(default)]
    append: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Edit {
    from: String,
    to: String,
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The paper scene with a case's edits; each `from` must occur exactly once.
fn apply(base: &str, case: &Case) -> String {
    let mut text = base.to_string();
    for e in &case.edit {
        let from = format!("{}\n", e.from);
        assert_eq!(
            text.matches(&from).count(),
            1,
            "case {}: `{}` must occur once in scenes/paper.toml",
            case.name,
            e.from
        );
        let to = if e.to.is_empty() { String::new() } else { format!("{}\n", e.to) };
        text = text.replacen(&from, &to, 1);
    }
    text + &case.append
}

fn assert_refused(name: &str, text: &str, expects: &[String]) {
    let origin = format!("bad_{name}.toml");
    let err = match Scene::from_toml_str(text, Path::new(&origin)) {
        Ok(_) => panic!("case {name} was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(err.starts_with(&origin), "{err}: does not name the file");
    assert!(!err.contains('\n'), "{err}: not one line");
    assert!(err.len() < 600, "{err}: not readable");
    let longest_number = err.split(|c: char| !c.is_ascii_digit()).map(str::len).max().unwrap_or(0);
    assert!(longest_number <= 15, "{err}: a number {longest_number} digits long");
    assert!(!err.contains("enum") && !err.contains("File"), "{err}: a Rust type name");
    for e in expects {
        assert!(err.contains(e.as_str()), "case {name}: message `{err}` lacks `{e}`");
    }
}

#[test]
fn every_malformed_scene_is_refused_naming_file_and_field() {
    let base = std::fs::read_to_string(root().join("scenes/paper.toml")).unwrap();
    let cases: Cases =
        toml::from_str(&std::fs::read_to_string(root().join("tests/scenes/malformed.toml")).unwrap()).unwrap();
    assert!(cases.case.len() >= 40, "expected the malformed-scene corpus, found {}", cases.case.len());
    for case in &cases.case {
        assert!(!case.expect.is_empty(), "case {} expects nothing", case.name);
        assert_refused(&case.name, &apply(&base, case), &case.expect);
    }
}

/// 1 001 UEs given as positions (the cap once held for `count` only).
#[test]
fn too_many_ue_positions_are_refused() {
    let base = std::fs::read_to_string(root().join("scenes/paper.toml")).unwrap();
    let a = base.find("positions_m = [").unwrap();
    let b = a + base[a..].find("\n]").unwrap() + 2;
    let ues: String = (0..1001).map(|i| format!("  [{:.2}, 10.0],\n", 100.0 + 0.05 * i as f64)).collect();
    let text = format!("{}positions_m = [\n{ues}]{}", &base[..a], &base[b..]);
    assert_refused(
        "too_many_ue_positions",
        &text,
        &["ues.positions_m".into(), "1001 UEs is more than the 1000".into()],
    );
}

#[test]
fn shipped_scenes_load() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for name in ["paper", "paper_eps003", "urban"] {
        let (scene, _) = Scene::load(&root.join(format!("scenes/{name}.toml"))).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(scene.slots, 300);
        assert!(scene.ues.len() >= 5);
    }
}

#[test]
fn paper_scene_values() {
    let (scene, _) = Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/paper.toml")).unwrap();
    assert!((scene.radio.propagation.kappa_per_m - 3.2094e-4).abs() < 1e-8);
    assert_eq!(scene.irs.elements(), 30);
    assert!((scene.radio.noise_w - 1e-21).abs() < 1e-33);
    assert_eq!(scene.ues.len(), 5);
    assert!((scene.epsilon - 0.01).abs() < 1e-15);
    let (eps3, _) = Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/paper_eps003.toml")).unwrap();
    assert!((eps3.epsilon - 0.03).abs() < 1e-15);
}

/// σ² as a density: −174 dBm/Hz over W = 1 GHz with a 10 dB noise figure is −74 dBm
/// (scenes/paper_thermal.toml); and a density that gives the paper's σ² makes the same plan
/// inputs, since a plan depends on σ², not on how the file wrote it.
#[test]
fn noise_as_a_density_over_the_bandwidth_with_a_noise_figure() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (thermal, thermal_solver) = Scene::load(&root.join("scenes/paper_thermal.toml")).unwrap();
    assert!((thermal.radio.noise_dbm + 74.0).abs() < 1e-12, "{}", thermal.radio.noise_dbm);
    assert!((thermal.radio.noise_w / 10f64.powf(-10.4) - 1.0).abs() < 1e-12);
    assert_eq!(thermal.radio.noise_density, Some((-174.0, 10.0)));
    let paper_text = std::fs::read_to_string(root.join("scenes/paper.toml")).unwrap();
    let line = paper_text.lines().find(|l| l.starts_with("noise_dbm =")).unwrap();
    let (total, _) = Scene::from_toml_str(
        &paper_text.replace(line, "noise_dbm = -74.0").replace("name = \"paper\"", "name = \"paper_thermal\""),
        Path::new("total.toml"),
    )
    .unwrap();
    assert_eq!(total.radio.noise_w, thermal.radio.noise_w);
    assert_eq!(total.fingerprint(), thermal.fingerprint());
    let summary = covert_twin::summary::SceneSummary::of(&thermal, &thermal_solver).to_text();
    assert!(summary.contains("-74.00 dBm: -174 dBm/Hz over the bandwidth, noise figure 10 dB"), "{summary}");
}

#[test]
fn drawn_ues_are_deterministic_and_inside_the_annulus() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/urban.toml");
    let (a, _) = Scene::load(&path).unwrap();
    let (b, _) = Scene::load(&path).unwrap();
    assert_eq!(a.ues, b.ues);
    for q in &a.ues {
        let r = q.xy().norm();
        assert!((90.0..=190.0).contains(&r), "r = {r}");
    }
    // κ came from the humid atmosphere, not a fixed value.
    assert!(a.radio.atmosphere.is_some() && a.radio.propagation.kappa_per_m > 5e-4);
}

#[test]
fn garbage_never_panics() {
    // Truncations of a valid file at every line: each is an error or a scene, never a panic.
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/paper.toml")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    for n in 0..lines.len() {
        let cut = lines[..n].join("\n");
        let _ = Scene::from_toml_str(&cut, Path::new("cut.toml"));
    }
    for junk in ["", "\u{0}", "[[[", "mission = 3", "ues = { positions_m = [[1e400, 0]] }"] {
        assert!(Scene::from_toml_str(junk, Path::new("junk.toml")).is_err());
    }
}
