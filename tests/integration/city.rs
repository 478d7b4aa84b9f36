//! Line of sight, one model for the planner, the verifier and the twin: segment blockage,
//! building shadows and the planner's half-plane restriction, checked against ray casts and
//! dense sampling; verify's line-of-sight rows; the twin's diagnosis; plans in the city.

use crate::common;

use std::path::Path;

use nalgebra::{Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use common::{root, small_scene, small_scene_text};
use covert_twin::los;
use covert_twin::plan::Scheme;
use covert_twin::scene::Building;
use covert_twin::settings::SolverSettings;
use covert_twin::twin::{self, Options};
use covert_twin::{planner, verify, Scene};

fn random_building(rng: &mut ChaCha8Rng) -> Building {
    let (x, y) = (rng.random_range(-60.0..60.0), rng.random_range(-60.0..60.0));
    let (w, d, h) = (rng.random_range(2.0..30.0), rng.random_range(2.0..30.0), rng.random_range(5.0..90.0));
    Building { min_m: [x, y, 0.0], max_m: [x + w, y + d, h] }
}

/// A random building, a ground point outside it, an altitude, and the building's shadow seen
/// from the point there (None where it casts none).
fn random_shadow(rng: &mut ChaCha8Rng) -> Option<(Building, Vector3<f64>, f64, los::Shadow)> {
    let b = random_building(rng);
    let g = Vector3::new(rng.random_range(-150.0..150.0), rng.random_range(-150.0..150.0), 0.0);
    let z = rng.random_range(30.0..70.0);
    if b.contains(&g, 0.0) {
        return None;
    }
    los::shadow(&b, &g, z).map(|shadow| (b, g, z, shadow))
}

/// The smallest distance from p to the box.
fn distance_to(b: &Building, p: &Vector3<f64>) -> f64 {
    (0..3).map(|a| (b.min_m[a] - p[a]).max(p[a] - b.max_m[a]).max(0.0).powi(2)).sum::<f64>().sqrt()
}

#[test]
fn segment_blockage_agrees_with_dense_sampling() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut blocked = 0;
    for _ in 0..3000 {
        let b = random_building(&mut rng);
        let a = Vector3::new(rng.random_range(-120.0..120.0), rng.random_range(-120.0..120.0), 0.0);
        // Half the segments aim through a point of the box (grazing and crossing), half anywhere.
        let c = if rng.random_bool(0.5) {
            let inner = Vector3::new(
                rng.random_range(b.min_m[0]..b.max_m[0]),
                rng.random_range(b.min_m[1]..b.max_m[1]),
                rng.random_range(0.0..b.max_m[2]),
            );
            a + (inner - a) * rng.random_range(0.5..3.0)
        } else {
            Vector3::new(rng.random_range(-120.0..120.0), rng.random_range(-120.0..120.0), rng.random_range(20.0..80.0))
        };
        if b.contains(&a, 0.0) {
            continue;
        }
        let samples = 4000;
        let step = (c - a).norm() / samples as f64;
        let nearest = (0..=samples)
            .map(|i| distance_to(&b, &(a + (c - a) * (i as f64 / samples as f64))))
            .fold(f64::INFINITY, f64::min);
        match los::blocker(std::slice::from_ref(&b), &a, &c) {
            Some(0) => {
                blocked += 1;
                assert!(nearest <= step, "blocked, but no sample within {step} m of the box ({nearest} m)");
            }
            None => assert!(nearest > 0.0, "clear, but a sample lies in the box"),
            Some(i) => panic!("one building, index {i}"),
        }
    }
    assert!(blocked > 300, "too few blocked cases to mean anything: {blocked}");
}

#[test]
fn shadow_region_agrees_with_ray_casts() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let (mut inside, mut outside) = (0, 0);
    for _ in 0..400 {
        let Some((b, g, z, shadow)) = random_shadow(&mut rng) else { continue };
        assert!(shadow.exact);
        for _ in 0..200 {
            let p = Vector3::new(rng.random_range(-200.0..200.0), rng.random_range(-200.0..200.0), z);
            let near_edge = shadow.region.planes.iter().any(|(n, c)| ((n.dot(&p.xy()) - c) / n.norm()).abs() < 1e-6);
            if near_edge {
                continue;
            }
            let cast = los::blocker(std::slice::from_ref(&b), &g, &p).is_some();
            assert_eq!(shadow.region.contains(&p.xy()), cast, "building {b:?}, ground point {g:?}, p {p:?}");
            if cast {
                inside += 1;
            } else {
                outside += 1;
            }
        }
    }
    assert!(inside > 1000 && outside > 1000, "{inside} shadowed, {outside} clear");
}

/// The planner's restriction at a local point outside a shadow is restrictive: every point of
/// the chosen half-plane is in line of sight of the ground point past that building.
#[test]
fn half_plane_restriction_is_restrictive() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut checked = 0;
    for _ in 0..300 {
        let Some((b, g, z, shadow)) = random_shadow(&mut rng) else { continue };
        let local = Vector2::new(rng.random_range(-200.0..200.0), rng.random_range(-200.0..200.0));
        let Some(((n, c), depth)) = shadow.region.outside_at(&local) else { continue };
        assert!(depth > 0.0);
        for _ in 0..300 {
            let p = Vector2::new(rng.random_range(-400.0..400.0), rng.random_range(-400.0..400.0));
            if n.dot(&p) < c + 1e-9 {
                continue;
            }
            let q = Vector3::new(p.x, p.y, z);
            assert!(los::blocker(std::slice::from_ref(&b), &g, &q).is_none(), "{q:?} in the half-plane but shadowed");
            checked += 1;
        }
    }
    assert!(checked > 10_000, "{checked}");
}

fn urban() -> (Scene, SolverSettings) {
    Scene::load(&root().join("scenes/urban.toml")).unwrap()
}

/// A plan whose UCJ is shadowed from a Willie that hears the UIRS in one slot is refused by
/// verify, which names the slot and the building.
#[test]
fn verify_names_the_slot_and_building_of_an_unjammed_willie() {
    let (scene, solver) = urban();
    let plan = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
    assert!(verify::verify(&scene, &plan).passed);
    let mut slots = plan.slots.clone();
    // A transmitting slot and a Willie that hears the UIRS there; the UCJ put behind a
    // building on the line from that Willie.
    let (n, m, i, q_j) = (1..scene.slots - 1)
        .filter(|&n| slots[n].p_a > 0.0)
        .find_map(|n| {
            let s = &slots[n];
            let g = covert_twin::links::SlotGains::with_phases(
                &scene,
                &s.q_r(),
                &s.q_j(),
                &s.irs_phases,
                covert_twin::links::Judging::of(&solver),
            );
            (0..scene.ues.len()).filter(|&m| m != s.ue && g.cascaded[m] > 0.0).find_map(|m| {
                scene.buildings.iter().enumerate().find_map(|(i, b)| {
                    let (c, _) = b.centre_and_half();
                    let target = Vector3::new(c.x, c.y, 0.5 * b.max_m[2]);
                    let w = scene.ues[m];
                    let q = w + (target - w) * (s.q_j[2] / target.z);
                    (scene.horizontal_distance_from_ap(&q) < scene.zone_radius_m
                        && los::blocker(&scene.buildings, &q, &w) == Some(i))
                    .then_some((n, m, i, q))
                })
            })
        })
        .expect("some slot where the UCJ can be hidden from a hearing Willie");
    slots[n].q_j = q_j.into();
    let v = verify::check_slots(&scene, &solver, &slots);
    let los = v.checks.iter().find(|c| c.name == "LOS Willies jammed").unwrap();
    assert!(los.required && los.worst_relative > 0.0 && los.slot == Some(n), "{los:?}");
    let detail = los.detail.as_deref().unwrap();
    assert!(detail.contains(&format!("UCJ→UE {m} blocked by buildings[{i}]")), "{detail}");
    assert!(!v.passed);
}

/// The urban scene planned as if in free space (its buildings removed), flown in the city:
/// the twin's diagnosis names the buildings that leave Willies unjammed, not the margin.
#[test]
fn twin_diagnosis_on_a_free_space_plan_names_buildings() {
    let (scene, solver) = urban();
    let p = common::free_space_plan(&scene, &solver, Scheme::Cd);
    let (report, _) =
        twin::simulate(&scene, &p, Options { trials: Some(100), allow_violations: true, ..Options::default() })
            .unwrap();
    let s = &report.summary;
    assert!(s.exact_covert_slot_fraction < 0.99, "{}", s.exact_covert_slot_fraction);
    assert!(!s.unjammed.is_empty());
    assert_eq!(s.zeta_short_other_slots, 0, "every shortfall is the buildings'");
    let text = report.to_text();
    assert!(text.contains("unjammed in slots") && text.contains("blocked by buildings["), "{text}");
    assert!(!text.contains("position margin is"), "the margin is blamed: {text}");
}

/// With the defaults, the city scenes plan, verify and fly covert, flown as planned.
#[test]
fn city_scenes_plan_verify_and_fly_covert() {
    for name in ["urban", "campus"] {
        let (scene, solver) = Scene::load(&root().join(format!("scenes/{name}.toml"))).unwrap();
        let p = planner::plan(&scene, &solver, Scheme::Cd, &mut []).unwrap();
        assert!(verify::verify(&scene, &p).passed, "{name}");
        let (report, _) = twin::simulate(&scene, &p, Options { trials: Some(200), ..Options::default() }).unwrap();
        let s = &report.summary;
        assert!(s.maee_planned > 0.0, "{name}");
        assert!(s.covert_slot_fraction >= 0.99, "{name}: covert {}", s.covert_slot_fraction);
        assert!(s.maee_flown >= 0.95 * s.maee_planned, "{name}: flown {} of planned {}", s.maee_flown, s.maee_planned);
        assert!(s.violations.is_empty(), "{name}: {:?}", s.violations);
    }
}

/// A UE walled in by buildings taller than the UAVs can be reached from nowhere: the planner
/// says so, naming the UE and the buildings.
#[test]
fn a_ue_no_position_reaches_is_a_plan_error_naming_it() {
    // Four 200 m walls round UE 0 at (−150.7, 56.8).
    let walls = [
        [-160.0, 46.0, -158.0, 68.0],
        [-144.0, 46.0, -142.0, 68.0],
        [-158.0, 46.0, -144.0, 48.0],
        [-158.0, 66.0, -144.0, 68.0],
    ];
    let mut text = small_scene_text(0.01);
    for w in walls {
        text += &format!("\n[[buildings]]\nmin_m = [{}, {}, 0.0]\nmax_m = [{}, {}, 200.0]\n", w[0], w[1], w[2], w[3]);
    }
    let (scene, solver) = Scene::from_toml_str(&text, Path::new("walled.toml")).unwrap();
    let err = planner::plan(&scene, &solver, Scheme::Jtcd, &mut []).unwrap_err().to_string();
    assert!(err.contains("UE 0 can be reached from no position") && err.contains("buildings["), "{err}");
}

/// A plan worth nothing (mAEE 0: some UE carries rate in no slot) says so, naming the UE and
/// why; a plan worth something does not. The harder street canyon of tests/fixtures, which
/// every start served at 0 before the window tours, and the halls, which they served at 0
/// before the passing tour's search, plan above 0 now; the halls in 22 s, where UE 0's
/// windows are a round trip of 19.5 s, do not.
#[test]
fn a_plan_worth_nothing_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let halls = std::fs::read_to_string(root().join("tests/fixtures/cities/halls.toml")).unwrap();
    let short = dir.path().join("halls_22s.toml");
    std::fs::write(&short, halls.replace("duration_s = 30.0", "duration_s = 22.0")).unwrap();
    for (scene, warned) in [
        (root().join("tests/fixtures/street_canyon_hard.toml"), false),
        (root().join("tests/fixtures/cities/halls.toml"), false),
        (short, true),
    ] {
        let scene = scene.display().to_string();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_covert-twin"))
            .arg("plan")
            .arg(&scene)
            .args(["--scheme", "cd", "--out"])
            .arg(dir.path().join("p.json"))
            .output()
            .unwrap();
        assert!(out.status.success());
        let text = String::from_utf8_lossy(&out.stdout);
        let p =
            covert_twin::plan::Plan::from_json(&std::fs::read_to_string(dir.path().join("p.json")).unwrap()).unwrap();
        let zero = p.metrics.maee == 0.0;
        assert_eq!(zero, warned, "{scene}: mAEE {}", p.metrics.maee);
        assert_eq!(text.contains(&format!("WARNING: mAEE is 0: UE {}", p.metrics.worst_ue)), zero, "{text}");
        if zero {
            assert!(text.contains("window places") && text.contains("the planner missed them"), "{text}");
        }
    }
}

/// A slot whose UIRS crosses the edge of Bob's shadow within the slot carries, as the plan
/// counts it, only what it carries in flight: its rate is the mean over the slot's planned
/// path (as the twin takes it over the flown one), below the waypoint's where the waypoint
/// is clear and the slot's later part behind the building; without the building, the
/// waypoint's rate bit for bit (the paper's model). Downtown's plan had counted such slots
/// whole at their waypoints and flown 0.94 of its mAEE.
#[test]
fn issue_32_a_slot_crossing_a_shadow_edge_counts_what_it_flies() {
    let (open, _) = small_scene(0.01);
    let bob = open.ues[0];
    // A low wall just east of Bob: it hides him from the UIRS's altitude east of some x.
    let wall = format!(
        "\n[[buildings]]\nmin_m = [{}, {}, 0.0]\nmax_m = [{}, {}, 10.0]\n",
        bob.x + 4.0,
        bob.y - 50.0,
        bob.x + 6.0,
        bob.y + 50.0
    );
    let (city, _) = Scene::from_toml_str(&(small_scene_text(0.01) + &wall), Path::new("walled.toml")).unwrap();
    let z = city.uirs.start.z;
    let hidden = |x: f64| los::blocker(&city.buildings, &Vector3::new(x, bob.y, z), &bob).is_some();
    let (mut lo, mut hi) = (bob.x + 6.5, bob.x + 150.0);
    assert!(!hidden(lo) && hidden(hi), "the wall does not cast the shadow the test expects");
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if hidden(mid) {
            hi = mid
        } else {
            lo = mid
        }
    }
    // Slot n's waypoint 0.3 m short of the edge, flying east at 12.5 m/s: clear at the
    // waypoint, hidden for the rest of the slot's second half.
    let v = 12.5;
    let n = 5;
    let slot_rates = |scene: &Scene| {
        let mut slots = planner::starts::hover_slots(scene);
        for (i, s) in slots.iter_mut().enumerate().take(n + 2).skip(n - 1) {
            let x = hi - 0.3 + v * scene.slot_s * (i as f64 - n as f64);
            s.set_state(covert_twin::scene::Craft::Uirs, Vector3::new(x, bob.y, z), Vector3::new(v, 0.0, 0.0));
            s.ue = 0;
            s.p_a = 0.1;
            s.irs_phases = scene.irs.aligned_phases(&scene.ap, &s.q_r(), &bob, scene.radio.propagation.wavelength_m);
        }
        (
            covert_twin::plan::slot_rate(scene, &slots[n]),
            covert_twin::plan::slot_rate_on(scene, covert_twin::settings::ObjectiveOver::Waypoint, &slots, n),
        )
    };
    let (at_waypoint, on_path) = slot_rates(&city);
    assert!(at_waypoint > 0.0, "the waypoint is clear");
    let share = on_path / at_waypoint;
    // The clear part of the slot's path, (0.3 + h) / 2h for the half-slot's travel h; a
    // little less (the phases, held, fall out of alignment away from the waypoint).
    let h = 0.5 * v * city.slot_s;
    let clear = (0.3 + h) / (2.0 * h);
    assert!(
        share <= clear + 0.02 && share >= clear - 0.08,
        "the slot counts {share} of its waypoint's rate, its path is clear for {clear}"
    );
    let (at_waypoint, on_path) = slot_rates(&open);
    assert!(
        at_waypoint > 0.0 && on_path.to_bits() == at_waypoint.to_bits(),
        "open field: {on_path} against {at_waypoint}"
    );
}
