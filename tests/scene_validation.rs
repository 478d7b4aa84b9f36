//! Every malformed scene in `tests/scenes/bad_*.toml` is refused with an error that names the
//! file and the field; its first lines (`# expect: …`) say what the message must contain.

use std::path::{Path, PathBuf};

use covert_twin::Scene;

fn bad_scenes() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/scenes exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("bad_")))
        .collect();
    files.sort();
    files
}

#[test]
fn every_malformed_scene_is_refused_naming_file_and_field() {
    let files = bad_scenes();
    assert!(files.len() >= 30, "expected the malformed-scene corpus, found {}", files.len());
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let expects: Vec<&str> = text.lines().filter_map(|l| l.strip_prefix("# expect: ")).collect();
        assert!(!expects.is_empty(), "{} has no `# expect:` line", path.display());
        let err = match Scene::load(&path) {
            Ok(_) => panic!("{} was accepted", path.display()),
            Err(e) => e.to_string(),
        };
        assert!(err.starts_with(&path.display().to_string()), "{err}: does not name the file");
        assert!(!err.contains('\n'), "{err}: not one line");
        for e in expects {
            assert!(err.contains(e), "{}: message `{err}` lacks `{e}`", path.display());
        }
    }
}

#[test]
fn shipped_scenes_load() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for name in ["paper", "paper_eps003", "urban"] {
        let scene = Scene::load(&root.join(format!("scenes/{name}.toml"))).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(scene.slots, 300);
        assert!(scene.ues.len() >= 5);
    }
}

#[test]
fn paper_scene_values() {
    let scene = Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/paper.toml")).unwrap();
    assert!((scene.radio.propagation.kappa_per_m - 3.2094e-4).abs() < 1e-8);
    assert_eq!(scene.irs.elements(), 30);
    assert!((scene.radio.noise_w - 1e-21).abs() < 1e-33);
    assert_eq!(scene.ues.len(), 5);
    assert!((scene.epsilon - 0.01).abs() < 1e-15);
    let eps3 = Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/paper_eps003.toml")).unwrap();
    assert!((eps3.epsilon - 0.03).abs() < 1e-15);
}

#[test]
fn drawn_ues_are_deterministic_and_inside_the_annulus() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/urban.toml");
    let a = Scene::load(&path).unwrap();
    let b = Scene::load(&path).unwrap();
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
