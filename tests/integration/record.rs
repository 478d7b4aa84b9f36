//! The Rerun recording, decoded with rerun's own decoder: entity paths, timelines, and one
//! logged row per slot.
#![cfg(feature = "record")]

use crate::common;

use common::{root, small_scene};
use covert_twin::plan::{self, Scheme};
use covert_twin::planner;
use covert_twin::record::{self, Sink};
use covert_twin::twin::{self, Options};

/// Plans the small scene with `scheme`, flies it with `trials` and records it to `path`.
fn record_small_scene(
    scheme: Scheme,
    trials: usize,
    path: &std::path::Path,
) -> (covert_twin::Scene, plan::Plan, covert_twin::twin::flight::Flight) {
    let (scene, solver) = small_scene(0.01);
    let p = planner::plan(&scene, &solver, scheme, &mut []).unwrap();
    let (report, flight) = twin::simulate(&scene, &p, Options { trials: Some(trials), ..Options::default() }).unwrap();
    record::record(Sink::File(path), &scene, &p, &flight, &report).unwrap();
    (scene, p, flight)
}

#[test]
fn recording_decodes_with_the_expected_entities_timelines_and_slots() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("recording.rrd");
    let (scene, p, flight) = record_small_scene(Scheme::Jtcd, 300, &path);
    // Written whole: no temporary file is left beside it.
    let names: Vec<String> =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names, vec!["recording.rrd".to_string()]);

    let c = record::inspect(&path).unwrap();
    for entity in [
        "/world",
        "/world/ground",
        "/world/zone",
        "/world/ap",
        "/world/ues",
        "/world/uirs",
        "/world/uirs/model",
        "/world/ucj",
        "/world/ucj/model",
        "/world/plan/uirs",
        "/world/plan/ucj",
        "/world/trail/uirs",
        "/world/trail/ucj",
        "/world/links/signal",
        "/world/links/jamming",
        "/plots/p_a_w",
        "/plots/p_j_hat_w",
        "/plots/rate_bps/flown",
        "/plots/speed_mps/uirs",
        "/plots/propulsion_w/ucj",
        "/plots/maee_bits_per_j",
        "/plots/zeta_star/ue0",
        "/plots/detection_error/ue0",
        "/summary",
    ] {
        assert!(c.entities.contains_key(entity), "missing {entity}; have {:?}", c.entities.keys().collect::<Vec<_>>());
    }
    let n = scene.slots;
    assert_eq!(c.timelines.get("slot"), Some(&n), "{:?}", c.timelines);
    assert_eq!(c.timelines.get("sim_time"), Some(&(flight.time_s.len())), "{:?}", c.timelines);
    assert_eq!(c.timelines.get("bsca_iteration"), Some(&p.history.len()));
    assert!(!c.timelines.contains_key("log_time"), "wall-clock time would make recordings differ");
    // One p_a per slot (plus the static series style), one pose per physics step.
    assert_eq!(c.entities["/plots/p_a_w"], n + 1);
    assert_eq!(c.entities["/world/links/signal"], n);
    assert_eq!(c.entities["/world/uirs"], flight.time_s.len());
}

/// Regression (issue 9): the layout went as the default blueprint only, and a viewer that showed the
/// recording before the blueprint arrived (connected before the data, as with `--spawn` or a
/// fast `--web-viewer`) kept its own heuristic grid (docs/viewer/live-default-only.png).
#[test]
fn issue_9_recording_activates_its_blueprint_so_a_viewer_connected_first_shows_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("recording.rrd");
    record_small_scene(Scheme::Cd, 100, &path);
    assert_eq!(record::inspect(&path).unwrap().blueprint_activation, Some([true, true]), "[make_active, make_default]");
}

#[test]
fn inspect_refuses_a_file_that_is_not_a_recording() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("junk.rrd");
    std::fs::write(&path, b"definitely not an rrd").unwrap();
    let err = record::inspect(&path).unwrap_err().to_string();
    assert!(err.contains("junk.rrd"), "{err}");
}

/// The Rust crate and the Python viewer/CLI that CI installs must speak the same version.
#[test]
fn rerun_versions_agree() {
    let pinned = std::fs::read_to_string(root().join(".ci/rerun-version")).unwrap().trim().to_string();
    let cargo = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    let line = cargo.lines().find(|l| l.starts_with("rerun = ")).unwrap();
    assert!(line.contains(&format!("\"={pinned}\"")), "Cargo.toml pins `{line}`, .ci/rerun-version says {pinned}");
}

/// Regression (issue 11): a recording missing 10 % of its bytes listed exactly like the whole one, and
/// one flipped byte in a length field made `inspect` try to allocate 28 PB. Damaged files are
/// refused with a clear line, and every allocation is bounded by the file's size.
#[test]
fn issue_11_inspect_refuses_damaged_recordings() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole.rrd");
    record_small_scene(Scheme::Iftr, 100, &whole);
    let bytes = std::fs::read(&whole).unwrap();
    assert!(record::inspect(&whole).is_ok());
    let mut flipped = bytes.clone();
    // The first frame's length field (after the 12-byte stream header and the 8-byte kind).
    flipped[12 + 8 + 6] ^= 0x40;
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty", Vec::new(), "empty"),
        ("truncated", bytes[..bytes.len() * 9 / 10].to_vec(), "truncated"),
        ("no_footer", bytes[..bytes.len() - 32].to_vec(), "footer"),
        ("flipped", flipped, "claims"),
        ("not_rrd", b"hello, this is not a recording at all".to_vec(), "no RRD stream header"),
    ];
    for (name, data, want) in cases {
        let path = dir.path().join(format!("{name}.rrd"));
        std::fs::write(&path, data).unwrap();
        let err = record::inspect(&path).expect_err(name).to_string();
        assert!(err.contains("not a whole recording") && err.contains(want), "{name}: {err}");
    }
}

/// A city recording draws, at the flight altitude, each building's no-fly footprint, each
/// UE's windows and serving pair, and slot by slot the jammer shadows of that slot's
/// Willies, so a viewer sees why the paths bend.
#[test]
fn city_recording_draws_no_fly_footprints_and_jammer_shadows() {
    let (scene, solver) = covert_twin::Scene::load(&root().join("scenes/urban.toml")).unwrap();
    let p = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
    let (report, flight) = twin::simulate(&scene, &p, Options { trials: Some(50), ..Options::default() }).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("urban.rrd");
    record::record(Sink::File(&path), &scene, &p, &flight, &report).unwrap();
    let c = record::inspect(&path).unwrap();
    assert!(c.entities.contains_key("/world/buildings"));
    // The urban buildings are below the flight altitude (50 m): no footprint to keep out of,
    // but shadows for the Willies behind them.
    assert!(!c.entities.contains_key("/world/no_fly/uirs"));
    assert!(c.entities.contains_key("/world/jammer_shadows"), "{:?}", c.entities.keys().collect::<Vec<_>>());
    let windows = c.entities.keys().filter(|e| e.starts_with("/world/windows/ue")).count();
    assert_eq!(windows, scene.ues.len(), "{:?}", c.entities.keys().collect::<Vec<_>>());
    assert!(c.entities.contains_key("/world/windows/pairs"));
    // A building above the flight altitude is a no-fly footprint for both UAVs.
    let tower =
        common::small_scene_text(0.01) + "\n[[buildings]]\nmin_m = [-16.0, -2.0, 0.0]\nmax_m = [-12.0, 2.0, 60.0]\n";
    let (scene, solver) = covert_twin::Scene::from_toml_str(&tower, std::path::Path::new("tower.toml")).unwrap();
    let p = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
    let (report, flight) = twin::simulate(&scene, &p, Options { trials: Some(50), ..Options::default() }).unwrap();
    record::record(Sink::File(&path), &scene, &p, &flight, &report).unwrap();
    let c = record::inspect(&path).unwrap();
    assert!(c.entities.contains_key("/world/no_fly/uirs") && c.entities.contains_key("/world/no_fly/ucj"));
}

/// Regression (issue 21): of 2 300 single-bit flips of a recording, 5 panicked inside arrow-ipc
/// and 1 aborted allocating 7.8·10¹⁸ bytes; a flip in the footer passed; `/dev/zero` was read
/// until memory ran out; and a flip inside a chunk's data that decoded to another value (a
/// float, a colour) passed, since RRF2 checksums only its footer. Random flips, byte writes,
/// truncations, splices, deletions and duplications of a small recording: every damaged file is
/// refused with a message naming a byte, and nothing panics or aborts.
#[test]
fn issue_21_inspect_survives_damaged_recordings() {
    use rand::{Rng, SeedableRng};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("small.rrd");
    record_small_scene(Scheme::Iftr, 20, &path);
    let whole = std::fs::read(&path).unwrap();
    let reference = record::contents(&whole).unwrap();
    assert!(reference.digest.is_some(), "the recorder ends the file with its digest");
    // Where the lengths live: each frame's 16-byte header.
    let mut framing = Vec::new();
    let mut pos = 12;
    loop {
        let kind = u64::from_le_bytes(whole[pos..pos + 8].try_into().unwrap());
        let len = u64::from_le_bytes(whole[pos + 8..pos + 16].try_into().unwrap()) as usize;
        framing.extend(pos..pos + 16);
        if kind == 0 {
            break;
        }
        pos += 16 + len;
    }
    let n = whole.len();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
    let (mut refused, mut unchanged, mut by_digest) = (0, 0, 0);
    let started = std::time::Instant::now();
    for case in 0..10_000 {
        let mut b = whole.clone();
        let what = match case % 8 {
            0 | 1 => {
                let i = rng.random_range(0..n);
                b[i] ^= 1 << rng.random_range(0..8);
                format!("bit flip at {i}")
            }
            2 => {
                let i = framing[rng.random_range(0..framing.len())];
                b[i] ^= 1 << rng.random_range(0..8);
                format!("bit flip in a frame header at {i}")
            }
            3 => {
                let i = rng.random_range(0..n);
                let v = rng.random::<u8>();
                b[i] = v;
                format!("byte {i} set to {v}")
            }
            4 => {
                let len = rng.random_range(0..n);
                b.truncate(len);
                format!("truncated to {len}")
            }
            5 => {
                let (a, len) = (rng.random_range(0..n), rng.random_range(1..64));
                let end = (a + len).min(n);
                b.drain(a..end);
                format!("bytes {a}..{end} deleted")
            }
            6 => {
                let (a, len, at) = (rng.random_range(0..n), rng.random_range(1..256), rng.random_range(0..n));
                let piece = whole[a..(a + len).min(n)].to_vec();
                b.splice(at..at, piece);
                format!("{len} bytes from {a} inserted at {at}")
            }
            _ => {
                let (a, len, at) = (rng.random_range(0..n), rng.random_range(1..256), rng.random_range(0..n));
                let end = (a + len).min(n);
                let piece = whole[a..end].to_vec();
                let to = (at + piece.len()).min(n);
                b[at..to].copy_from_slice(&piece[..to - at]);
                format!("bytes {a}..{end} copied over {at}")
            }
        };
        let result = std::panic::catch_unwind(|| record::contents(&b))
            .unwrap_or_else(|_| panic!("case {case} ({what}): inspect panicked"));
        match result {
            Err(e) => {
                assert!(e.contains("byte"), "case {case} ({what}): the message names no byte: {e}");
                refused += 1;
                by_digest += usize::from(e.contains("digest chunk does not hold"));
            }
            Ok(c) => {
                assert!(b == whole, "case {case} ({what}): a damaged file passed as whole: {c:?}");
                unchanged += 1;
            }
        }
    }
    eprintln!("{refused} refused ({by_digest} by the digest alone), {unchanged} left unchanged by their damage, in {:.1} s ({n} bytes)", started.elapsed().as_secs_f64());
    // The changes that decode to other valid values (one in ten) are seen by the digest only.
    assert!(by_digest > 0, "no damage reached the digest check");
    assert_eq!(record::contents(&whole).unwrap().entities, reference.entities);
    // A device is not a recording, and is not read to its (missing) end.
    if std::path::Path::new("/dev/zero").exists() {
        let err = record::inspect(std::path::Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(err.contains("not a regular file"), "{err}");
    }
}

/// Regression (issue 36): a Willie that appears in flight is a warden of the twin's scene
/// only; the recording indexed its colours by the mission's listeners and panicked. It draws
/// the wardens (the scene's and the one that appears) and each one's ζ* plot.
#[test]
fn issue_36_a_recording_with_an_appearing_willie_draws_every_warden() {
    let events = "\n[wardens]\npositions_m = [[0.0, -60.0]]\n\n[[events]]\nat_s = 3.0\nkind = \"willie_appears\"\nposition_m = [50.0, 50.0]\n\n[[events]]\nat_s = 5.0\nkind = \"ue_leaves\"\nue = 2\n";
    let text = common::small_scene_text(0.01) + events;
    let (scene, solver) = covert_twin::Scene::from_toml_str(&text, std::path::Path::new("events.toml")).unwrap();
    let p = planner::plan(&scene, &solver, Scheme::Cd, &mut []).unwrap();
    let (report, flight) = twin::simulate(&scene, &p, Options { trials: Some(50), ..Options::default() }).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("events.rrd");
    record::record(Sink::File(&path), &scene, &p, &flight, &report).unwrap();
    let c = record::inspect(&path).unwrap();
    for entity in ["/world/wardens", "/plots/zeta_star/warden0", "/plots/zeta_star/warden1"] {
        assert!(c.entities.contains_key(entity), "{entity}: {:?}", c.entities.keys().collect::<Vec<_>>());
    }
}
