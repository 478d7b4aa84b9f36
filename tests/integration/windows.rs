//! Windows: each UE's places of sight at the UIRS's altitude against ray casts, the window
//! tours (flyable and covert before any block runs), the routes around tall buildings, and
//! the diagnosis of a plan worth nothing ("no window" against "missed").

use crate::common;

use std::path::Path;

use nalgebra::{Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use common::{root, small_scene_text};
use covert_twin::los;
use covert_twin::pipeline;
use covert_twin::planner::starts::{self, routes, Start};
use covert_twin::windows::{Reach, Windows};
use covert_twin::{verify, Scene};

fn city(path: &str) -> (Scene, covert_twin::settings::SolverSettings) {
    Scene::load(&root().join(path)).unwrap()
}

const CITIES: [&str; 5] = [
    "scenes/campus.toml",
    "scenes/street_canyon.toml",
    "tests/fixtures/cities/downtown.toml",
    "tests/fixtures/cities/halls.toml",
    "tests/fixtures/cities/tower.toml",
];

/// At random points of the UIRS's altitude, the sign of a window layer's depth outside the
/// shadows of the AP and of each UE is what a ray cast to that ground point says (points
/// within 1e-6 m of a shadow's edge left out); every grid window is clear by ray casts.
#[test]
fn window_regions_agree_with_ray_casts() {
    let mut rng = ChaCha8Rng::seed_from_u64(32);
    for path in ["tests/fixtures/cities/downtown.toml", "tests/fixtures/cities/halls.toml", "scenes/street_canyon.toml"]
    {
        let (scene, solver) = city(path);
        let w = Windows::of(&scene, &solver);
        let z = w.uirs.altitude_m;
        let grounds: Vec<Vector3<f64>> = std::iter::once(scene.ap).chain(scene.ues.iter().copied()).collect();
        let (mut hidden, mut seen) = (0, 0);
        for _ in 0..4000 {
            let p = Vector2::new(rng.random_range(-200.0..200.0), rng.random_range(-200.0..200.0));
            let q = Vector3::new(p.x, p.y, z);
            if scene.buildings.iter().any(|b| b.contains(&q, 0.0)) {
                continue;
            }
            for (g, ground) in grounds.iter().enumerate() {
                let depth = w.uirs.depth_at(&p, g);
                if depth.abs() < 1e-6 {
                    continue;
                }
                let blocked = los::blocker(&scene.buildings, ground, &q).is_some();
                assert_eq!(depth < 0.0, blocked, "{path}: ground point {g}, place {p:?}, depth {depth}");
                if blocked {
                    hidden += 1;
                } else {
                    seen += 1;
                }
            }
        }
        assert!(hidden > 500 && seen > 500, "{path}: {hidden} hidden, {seen} in sight");
        for (k, places) in w.of_ue.iter().enumerate() {
            assert!(!places.is_empty(), "{path}: UE {k} has no window");
            for &i in places {
                let q = w.uirs.position(i);
                assert!(
                    los::blocker(&scene.buildings, &scene.ap, &q).is_none()
                        && los::blocker(&scene.buildings, &q, &scene.ues[k]).is_none(),
                    "{path}: window {q:?} of UE {k} is blocked"
                );
                assert!(
                    scene.horizontal_distance_from_ap(&q) <= scene.zone_radius_m,
                    "{path}: window {q:?} outside the zone"
                );
            }
        }
    }
}

/// Every window tour of every city scene that is offered as a start passes the verifier's
/// check of every constraint (flyable, covert, clear of buildings) before any block runs;
/// one that would break one is refused, naming it. Every scene but the downtown grid (whose
/// tracked tours break the limits today: refused) has a window tour to offer.
#[test]
fn every_window_start_is_flyable_and_covert_before_the_blocks() {
    for path in CITIES {
        let (scene, solver) = city(path);
        let tours = starts::windows::tours(&scene, &solver, 4);
        assert!(!tours.is_empty(), "{path}: no window tour");
        let mut made = 0;
        for t in &tours {
            let start = starts::make(&scene, &solver, t);
            let slots = match start.slots {
                Ok(slots) => slots,
                Err(e) => {
                    assert!(
                        matches!(
                            e,
                            covert_twin::planner::PlanError::StartBreaks { .. }
                                | covert_twin::planner::PlanError::TourTracking { .. }
                        ),
                        "{path}: {e}"
                    );
                    continue;
                }
            };
            made += 1;
            let check = verify::check_slots(&scene, &solver, &slots);
            assert!(check.passed, "{path}: {} breaks {:?}", t.label(), check.failures().next().map(|c| c.name));
        }
        // Downtown's were all refused once: its tracking programs ended inexact far outside
        // the acceleration limit and were accepted, their legs cutting the towers' corners.
        assert!(made > 0, "{path}: every window tour was refused");
    }
}

/// The pair a passing tour moves a stop to is a serving pair of that UE (a window of the
/// UIRS, a UCJ place that covers it, confirmed by ray casts), and no farther out of the way
/// than a serving pair of the same grids: asked to pass one of `pairs`' own, it detours by
/// at most that pair's step on either grid.
#[test]
fn a_passed_pair_serves_its_ue_with_the_least_detour() {
    for path in ["scenes/street_canyon.toml", "tests/fixtures/cities/halls.toml"] {
        let (scene, solver) = city(path);
        let w = Windows::of(&scene, &solver);
        for bob in 0..scene.ues.len() {
            let hub = [[scene.uirs.start.xy(), scene.ucj.start.xy()]];
            for p in w.pairs(&scene, &solver, bob, 4, 20.0, &hub).into_iter().filter(|p| p.sinr >= 10.0) {
                let at = [p.q_r.xy(), p.q_j.xy()];
                let got = w
                    .pair_between(&scene, &solver, bob, at, at, false)
                    .unwrap_or_else(|| panic!("{path}: UE {bob} has no pair passing {at:?}"));
                assert!(
                    w.of_ue[bob].contains(&got.places.0) && w.covers(&scene, got.places.0, got.places.1, bob),
                    "{path}: UE {bob}: not a serving pair"
                );
                let again = covert_twin::windows::pair_sinr(
                    &scene,
                    &solver,
                    bob,
                    &got.q_r,
                    &got.q_j,
                    covert_twin::windows::initial_p_j(&scene),
                );
                assert!(got.sinr > 0.0 && again == got.sinr, "{path}: UE {bob}: SINR {} against {again}", got.sinr);
                let detour = 2.0 * ((got.q_r - p.q_r).norm() + (got.q_j - p.q_j).norm());
                assert!(
                    detour <= 2.0 * (2.0 + 3.0) * w.step_m * 2f64.sqrt() + 1e-9,
                    "{path}: UE {bob}: detour {detour:.1} m past {at:?}"
                );
            }
        }
    }
}

/// A route keeps outside every box that reaches the altitude, and the leg law starts and
/// ends where it should, never runs backwards and stays within its speed.
#[test]
fn routes_go_around_tall_buildings_within_the_law() {
    let (scene, _) = city("tests/fixtures/cities/downtown.toml");
    let obstacles = routes::Obstacles::of(&scene, covert_twin::scene::Craft::Uirs);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let tall: Vec<_> = scene.buildings.iter().filter(|b| b.max_m[2] > scene.uirs.start.z).collect();
    assert_eq!(tall.len(), 2);
    let mut around = 0;
    for _ in 0..300 {
        let p = |rng: &mut ChaCha8Rng| Vector2::new(rng.random_range(-140.0..140.0), rng.random_range(-140.0..140.0));
        let (a, b) = (p(&mut rng), p(&mut rng));
        let inside =
            |x: &Vector2<f64>| tall.iter().any(|t| t.contains(&Vector3::new(x.x, x.y, scene.uirs.start.z), 3.0));
        if inside(&a) || inside(&b) {
            continue;
        }
        let Some(route) = obstacles.route(&a, &b) else { continue };
        around += usize::from(route.len() > 2);
        for w in route.windows(2) {
            for s in 0..=200 {
                let x = w[0] + (w[1] - w[0]) * (s as f64 / 200.0);
                let q = Vector3::new(x.x, x.y, scene.uirs.start.z);
                assert!(
                    tall.iter().all(|t| !t.contains(&q, scene.uirs.body_radius_m)),
                    "route {route:?} enters a tower at {q:?}"
                );
            }
        }
        assert!(routes::length(&route) + 1e-9 >= (b - a).norm());
    }
    assert!(around > 20, "too few routes bent round a tower: {around}");
    let law = routes::Law { v_in: 5.0, v_out: 0.0, v_max: 20.0, accel: 4.0 };
    for length in [3.0, 40.0, 300.0] {
        let least = law.least_time(length);
        for stretch in [1.0, 1.3, 2.0] {
            let duration = least * stretch;
            let mut last = 0.0;
            for i in 0..=400 {
                let t = duration * i as f64 / 400.0;
                let s = law.arc_at(length, duration, t);
                assert!(s + 1e-9 >= last, "backwards at {t} of {duration} on {length} m");
                assert!((s - last) <= 20.0 * duration / 400.0 * 1.001 + 1e-9, "too fast at {t}");
                last = s;
            }
            assert!((law.arc_at(length, duration, duration) - length).abs() < 1e-6 * length.max(1.0));
            assert!(law.arc_at(length, duration, 0.0).abs() < 1e-12);
        }
    }
}

/// A leg timed along a bent route: it starts and ends where it should, never runs
/// backwards, keeps its speed, and takes each corner no faster than its turn allows
/// (a right angle within the corner deviation; a reversal at rest).
#[test]
fn a_leg_slows_for_the_corners_of_its_route() {
    let law = routes::Law { v_in: 0.0, v_out: 0.0, v_max: 24.0, accel: 5.4 };
    let route = [Vector2::new(0.0, 0.0), Vector2::new(100.0, 0.0), Vector2::new(100.0, 80.0), Vector2::new(40.0, 80.0)];
    let profile = routes::Profile::along(&route, law);
    let straight = law.least_time(routes::length(&route));
    assert!(profile.least_time() > straight, "the corners cost no time: {} against {straight}", profile.least_time());
    let corner = routes::turn_speed(
        Vector2::new(1.0, 0.0),
        Vector2::new(0.0, 1.0),
        law.accel,
        law.v_max,
        routes::CORNER_DEVIATION_M,
    );
    assert!(corner > 0.0 && corner < law.v_max);
    assert_eq!(routes::turn_speed(Vector2::new(1.0, 0.0), Vector2::new(-1.0, 0.0), law.accel, law.v_max, 3.0), 0.0);
    assert_eq!(
        routes::turn_speed(Vector2::new(1.0, 0.0), Vector2::new(2.0, 0.0), law.accel, law.v_max, 3.0),
        law.v_max
    );
    for stretch in [0.8, 1.0, 1.5] {
        let duration = profile.least_time() * stretch;
        let steps = 2000;
        let dt = duration / steps as f64;
        let arc: Vec<f64> = (0..=steps).map(|i| profile.arc_at(duration, i as f64 * dt)).collect();
        assert!(
            arc[0].abs() < 1e-9 && (arc[steps] - routes::length(&route)).abs() < 1e-6,
            "ends {} {}",
            arc[0],
            arc[steps]
        );
        for (i, w) in arc.windows(2).enumerate() {
            assert!(w[1] + 1e-9 >= w[0], "backwards at step {i}");
            assert!((w[1] - w[0]) / dt <= law.v_max / stretch.min(1.0) * 1.001 + 1e-9, "too fast at step {i}");
        }
        if stretch >= 1.0 {
            // Through the corners (arc 100 and 180) no faster than the turn allows.
            for c in [100.0, 180.0] {
                let i = arc.iter().position(|&s| s >= c).unwrap().clamp(1, steps);
                assert!(
                    (arc[i] - arc[i - 1]) / dt <= corner * 1.05 + 0.5,
                    "{:.2} m/s through the corner at {c} m (stretch {stretch})",
                    (arc[i] - arc[i - 1]) / dt
                );
            }
        }
    }
}

/// The diagnosis of a city plan worth nothing tells a UE that has no window (walled in by
/// towers), one whose every window is heard by a Willie no UCJ place can jam (Bob and that
/// Willie in one courtyard, the UCJ below its walls), and windows the planner missed.
#[test]
fn diagnosis_tells_no_window_from_missed() {
    // UE 0 of the small scene walled in by towers above the flight altitude.
    let (walled, solver) = {
        let mut text = small_scene_text(0.01);
        let (scene, _) = Scene::from_toml_str(&text, Path::new("small.toml")).unwrap();
        let u = scene.ues[0];
        for [x0, y0, x1, y1] in
            [[-10.0, -10.0, -8.0, 10.0], [8.0, -10.0, 10.0, 10.0], [-8.0, -10.0, 8.0, -8.0], [-8.0, 8.0, 8.0, 10.0]]
        {
            text += &format!(
                "\n[[buildings]]\nmin_m = [{}, {}, 0.0]\nmax_m = [{}, {}, 200.0]\n",
                u.x + x0,
                u.y + y0,
                u.x + x1,
                u.y + y1
            );
        }
        Scene::from_toml_str(&text, Path::new("walled.toml")).unwrap()
    };
    assert_eq!(Windows::of(&walled, &solver).reach(&walled)[0], Reach::NoWindow);
    let text = pipeline::diagnosis(&walled, &solver, 0);
    assert!(text.contains("UE 0 has no window") && text.contains("cannot serve it"), "{text}");
    // Every other UE of that scene has windows with serving pairs: "missed".
    let text = pipeline::diagnosis(&walled, &solver, 1);
    assert!(text.contains("the planner missed them"), "{text}");

    // UE 1 moved a metre from UE 0, both in one courtyard of 30 m walls, the UCJ flying at
    // 20 m (below them).
    let mut text = small_scene_text(0.01).replacen("[128.9, 51.8]", "[-149.7, 56.8]", 1);
    text = text.replacen("start_m = [3.0, 0.0, 50.0]", "start_m = [3.0, 0.0, 20.0]", 1);
    assert!(
        text.contains("start_m = [3.0, 0.0, 20.0]") && text.contains("[-149.7, 56.8]"),
        "the small scene is not what the test expects"
    );
    let mid = Vector2::new(-150.2, 56.8);
    let half = 12.0;
    for [x0, y0, x1, y1] in [
        [-half - 2.0, -half - 2.0, -half, half + 2.0],
        [half, -half - 2.0, half + 2.0, half + 2.0],
        [-half, -half - 2.0, half, -half],
        [-half, half, half, half + 2.0],
    ] {
        text += &format!(
            "\n[[buildings]]\nmin_m = [{}, {}, 0.0]\nmax_m = [{}, {}, 30.0]\n",
            mid.x + x0,
            mid.y + y0,
            mid.x + x1,
            mid.y + y1
        );
    }
    let (yard, solver) = Scene::from_toml_str(&text, Path::new("courtyard.toml")).unwrap();
    let reach = Windows::of(&yard, &solver).reach(&yard);
    assert!(matches!(reach[0], Reach::NoJammerPlace { .. }), "{reach:?}");
    let text = pipeline::diagnosis(&yard, &solver, 0);
    assert!(text.contains("cannot serve it covertly"), "{text}");
}

/// The diagnosis tells windows that no flight of the mission can reach from windows the
/// planner missed: halls' UE 0 has windows only in the far south-west (the library beside
/// the AP hides the rest), a round trip of about 20 s from the starts; in 30 s it is
/// missed, in 10 s out of reach, and the other UEs, whose windows lie about the starts,
/// stay served.
#[test]
fn issue_32_diagnosis_tells_windows_out_of_reach_from_missed() {
    let path = root().join("tests/fixtures/cities/halls.toml");
    let full = std::fs::read_to_string(&path).unwrap();
    let (scene, solver) = Scene::from_toml_str(&full, &path).unwrap();
    let Reach::Served { round_trip_s, .. } = Windows::of(&scene, &solver).reach(&scene)[0] else {
        panic!("UE 0 of halls has windows in reach")
    };
    assert!((15.0..29.9).contains(&round_trip_s), "UE 0's nearest window is a round trip of {round_trip_s} s");
    assert!(pipeline::diagnosis(&scene, &solver, 0).contains("the planner missed them"));

    let short = full.replacen("duration_s = 30.0", "duration_s = 10.0", 1);
    assert_ne!(short, full, "halls is not what the test expects");
    let (scene, solver) = Scene::from_toml_str(&short, &path).unwrap();
    let reach = Windows::of(&scene, &solver).reach(&scene);
    assert!(matches!(reach[0], Reach::OutOfReach { round_trip_s, .. } if round_trip_s > 9.9), "{reach:?}");
    let text = pipeline::diagnosis(&scene, &solver, 0);
    assert!(
        text.contains("longer than the mission's 9.9 s") && text.contains("cannot serve it in this mission"),
        "{text}"
    );
    assert!(matches!(reach[4], Reach::Served { .. }), "{reach:?}");
}

/// The round-trip bound lies below the quickest flight the planner's dynamics allow: a
/// UAV at rest flown at full acceleration (to the speed limit), braked to rest at the far
/// point and flown back the same way, stepped slot by slot as the plan's states are.
#[test]
fn issue_32_the_round_trip_bound_is_below_the_quickest_flight() {
    let (v_max, a_max, dt) = (25.0, 6.0, 0.1);
    for d in [5.0, 30.0, 52.0, 104.0, 200.0, 380.0] {
        // Out: the quickest rest-to-rest flight over d on the slot grid (bang-bang with a
        // cruise), by stepping until braking from the next speed would overshoot.
        let (mut x, mut v, mut t) = (0.0f64, 0.0f64, 0.0f64);
        while x < d - 1e-9 {
            let faster = (v + a_max * dt).min(v_max);
            let brake = faster * faster / (2.0 * a_max);
            let next = if x + 0.5 * (v + faster) * dt + brake <= d { faster } else { (v - a_max * dt).max(0.0) };
            let step = 0.5 * (v + next) * dt;
            if step <= 1e-12 {
                // Creep the last bit at the least speed a slot allows.
                x = d;
            } else {
                x += step;
            }
            v = next;
            t += dt;
        }
        let flown = 2.0 * t;
        let bound = covert_twin::windows::least_round_trip_s(d, v_max, a_max, dt);
        assert!(bound <= flown + 1e-9, "d = {d} m: bound {bound} s above a flight of {flown} s");
        assert!(bound >= 0.5 * flown - 2.0 * dt, "d = {d} m: bound {bound} s far below the flight of {flown} s");
    }
}

/// A passing tour turns within a pair's rooms: wherever in them the two UAVs are, the UIRS
/// sees the AP and Bob, inside the zone, and the UCJ sees every Willie that hears the UIRS
/// there, and Bob not where its place hides from him (ray casts at random points of the
/// rooms of every UE's passing places, with and without hiding).
#[test]
fn issue_32_a_pairs_rooms_keep_it_serving_at_random_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(3232);
    for path in ["tests/fixtures/cities/halls.toml", "scenes/street_canyon.toml", "tests/fixtures/cities/downtown.toml"]
    {
        let (scene, solver) = city(path);
        let w = Windows::of(&scene, &solver);
        let (z_r, z_j) = (w.uirs.altitude_m, w.ucj.altitude_m);
        let seen = |a: &Vector3<f64>, b: &Vector3<f64>| los::blocker(&scene.buildings, a, b).is_none();
        let within = |rng: &mut ChaCha8Rng, c: Vector3<f64>, r: f64| loop {
            let d = Vector3::new(rng.random_range(-r..=r), rng.random_range(-r..=r), 0.0);
            if d.norm() <= r {
                return c + d;
            }
        };
        let (mut roomy, mut hidden) = (0, 0);
        for (bob, hide) in (0..scene.ues.len()).flat_map(|b| [(b, false), (b, true)]) {
            let places = w.passing_places(&scene, bob, hide);
            assert!(hide || !places.is_empty(), "{path}: UE {bob} has no passing place");
            hidden += usize::from(hide && !places.is_empty());
            for &(i, room) in places.iter().step_by(places.len().div_ceil(12).max(1)) {
                let q_r = w.uirs.position(i);
                assert_eq!(q_r.z, z_r);
                let jam: Vec<(usize, f64)> = w.jamming_places(&scene, bob, i, room, hide).collect();
                assert!(!jam.is_empty(), "{path}: UE {bob}: passing place {q_r:?} has no jamming place");
                roomy += usize::from(room >= 3.0);
                for &(j, room_j) in jam.iter().step_by(jam.len().div_ceil(4)) {
                    for _ in 0..20 {
                        let (p, q) = (within(&mut rng, q_r, room), within(&mut rng, w.ucj.position(j), room_j));
                        assert!(
                            q.z == z_j
                                && scene.horizontal_distance_from_ap(&p) <= scene.zone_radius_m
                                && scene.horizontal_distance_from_ap(&q) <= scene.zone_radius_m,
                            "{path}: outside the zone"
                        );
                        assert!(
                            seen(&scene.ap, &p) && seen(&p, &scene.ues[bob]),
                            "{path}: UE {bob}: the UIRS at {p:?}, {room:.2} m from {q_r:?}, is blocked"
                        );
                        assert!(
                            !hide || !seen(&q, &scene.ues[bob]),
                            "{path}: UE {bob}: the UCJ at {q:?}, {room_j:.2} m from a place hidden from him, sees him"
                        );
                        for (m, willie) in scene.ues.iter().enumerate().filter(|&(m, _)| m != bob) {
                            if seen(&p, willie) {
                                assert!(seen(&q, willie), "{path}: UE {bob}: Willie {m} hears the UIRS at {p:?} and the UCJ at {q:?} ({room_j:.2} m from its place) does not jam him");
                            }
                        }
                    }
                }
            }
        }
        assert!(roomy > 0, "{path}: every room is under 3 m");
        assert!(hidden > 0, "{path}: no UE has a passing place with the UCJ hidden from him");
    }
}

/// A stop passed on a straight line is passed at full speed, one at the end of a spur at
/// rest, a right angle at the speed its room allows (more room, faster); the ends at the
/// speed asked, and no stop faster than speeding up from the one before allows.
#[test]
fn issue_32_pass_speeds_follow_the_turns_and_the_rooms() {
    let (a, v) = (6.0, 25.0);
    let p = |x: f64, y: f64| Vector2::new(x, y);
    let straight = [vec![p(0.0, 0.0), p(100.0, 0.0)], vec![p(100.0, 0.0), p(200.0, 0.0)]];
    let legs: Vec<&[Vector2<f64>]> = straight.iter().map(Vec::as_slice).collect();
    assert_eq!(routes::pass_speeds(&legs, &[0.0, 3.0, 0.0], a, v, v), vec![v, v, v]);
    let spur = [vec![p(0.0, 0.0), p(100.0, 0.0)], vec![p(100.0, 0.0), p(0.0, 0.0)]];
    let legs: Vec<&[Vector2<f64>]> = spur.iter().map(Vec::as_slice).collect();
    assert_eq!(routes::pass_speeds(&legs, &[0.0, 12.0, 0.0], a, v, v)[1], 0.0);
    let corner = [vec![p(0.0, 0.0), p(100.0, 0.0)], vec![p(100.0, 0.0), p(100.0, 100.0)]];
    let legs: Vec<&[Vector2<f64>]> = corner.iter().map(Vec::as_slice).collect();
    let tight = routes::pass_speeds(&legs, &[0.0, 3.0, 0.0], a, v, 0.0);
    let wide = routes::pass_speeds(&legs, &[0.0, 12.0, 0.0], a, v, 0.0);
    assert!(tight[1] > 0.0 && tight[1] < wide[1] && wide[1] < v, "{tight:?} {wide:?}");
    assert_eq!((tight[0], tight[2]), (0.0, 0.0));
    let short = [vec![p(0.0, 0.0), p(1.0, 0.0)], vec![p(1.0, 0.0), p(200.0, 0.0)]];
    let legs: Vec<&[Vector2<f64>]> = short.iter().map(Vec::as_slice).collect();
    assert!((routes::pass_speeds(&legs, &[0.0, 12.0, 0.0], a, v, 0.0)[1] - (2.0 * a).sqrt()).abs() < 1e-12);
}

/// The halls, whose window tours all served some UE in no slot before the passing tour's
/// search (UE 0's windows far south-west, UE 2's at the end of a spur: the dwelling tours
/// miss them, and a tour through them at rest at the starts does not fit 30 s), have a
/// start that serves every UE before the blocks run, and it passes every check.
#[test]
fn issue_32_halls_have_a_start_that_serves_every_ue() {
    let (scene, solver) = city("tests/fixtures/cities/halls.toml");
    let tours = starts::windows::tours(&scene, &solver, 2);
    let serving = tours
        .iter()
        .filter_map(|t| starts::make(&scene, &solver, t).slots.ok())
        .find(|slots| covert_twin::plan::metrics(&scene, solver.objective_over, slots).maee > 0.0);
    let slots = serving.unwrap_or_else(|| {
        panic!("no window tour of {:?} serves every UE", tours.iter().map(|t| t.label()).collect::<Vec<_>>())
    });
    assert!(verify::check_slots(&scene, &solver, &slots).passed);
}

/// Whether some slot of `slots` serves UE `bob` (p_a > 0) with the UCJ hidden from him.
fn served_unjammed(scene: &Scene, slots: &[covert_twin::plan::Slot], bob: usize) -> bool {
    slots
        .iter()
        .any(|s| s.ue == bob && s.p_a > 0.0 && covert_twin::links::jam_gains(scene, &Vector3::from(s.q_j))[bob] == 0.0)
}

/// The halls' quickest pass planned only UCJ places that see Bob: every served slot was
/// jammed (SINR below 1, the plan 0.018 of free space). Through the windows where the UCJ
/// hides from each Bob, the start serves every UE unjammed in some slot, passes every check,
/// and is worth more than every window start that does not hide.
#[test]
fn issue_32_halls_unjammed_pass_serves_each_bob_unjammed() {
    let (scene, solver) = city("tests/fixtures/cities/halls.toml");
    let tours = starts::windows::tours(&scene, &solver, 2);
    let worth = |t: &starts::tours::Tour| {
        starts::make(&scene, &solver, t)
            .slots
            .ok()
            .map(|s| (covert_twin::plan::metrics(&scene, solver.objective_over, &s).maee, s))
    };
    let (hiding, others): (Vec<_>, Vec<_>) = tours.iter().partition(|t| t.label().contains("unjammed"));
    assert!(!hiding.is_empty(), "no unjammed pass among {:?}", tours.iter().map(|t| t.label()).collect::<Vec<_>>());
    let best_other = others.iter().filter_map(|&t| worth(t)).map(|w| w.0).fold(0.0, f64::max);
    for t in hiding {
        let (maee, slots) = worth(t).unwrap_or_else(|| panic!("{} cannot be flown", t.label()));
        assert!(verify::check_slots(&scene, &solver, &slots).passed, "{}", t.label());
        assert!(maee > best_other, "{}: {maee} bits/J, not above the other window starts' {best_other}", t.label());
        for bob in 0..scene.ues.len() {
            assert!(served_unjammed(&scene, &slots, bob), "{}: UE {bob} is never served unjammed", t.label());
        }
    }
}

/// Campus's passing window tour served UE 1 jammed in every slot (its initial mAEE 2 635
/// bits/J, the plan 0.38 of free space): its pair's UCJ place hid from UE 1, so the pair's
/// SINR was his unjammed one, but the UCJ's room did not keep it hidden and the tracked pass
/// swung into his view. Every pair whose UCJ place hides from its Bob now has a UCJ room that
/// keeps it hidden (ray casts at random points of the room); the passing tour
/// serves every UE unjammed in some slot and is worth more than 10⁵ bits/J before the blocks.
#[test]
fn issue_32_campus_pass_keeps_the_ucj_hidden_where_its_pair_assumed() {
    let (scene, solver) = city("scenes/campus.toml");
    let w = Windows::of(&scene, &solver);
    let mut rng = ChaCha8Rng::seed_from_u64(3233);
    let mut hidden = 0;
    for bob in 0..scene.ues.len() {
        let starts2 = [scene.uirs.start.xy(), scene.ucj.start.xy()];
        let mut pairs = w.pairs(&scene, &solver, bob, 8, 20.0, &[starts2]);
        pairs.extend(w.pairs_between(&scene, &solver, bob, starts2, starts2, true, 8));
        for p in pairs {
            if !w.hides(p.places.1, bob) {
                continue;
            }
            hidden += 1;
            let room = w.rooms(&scene, &p)[1];
            for _ in 0..50 {
                let d = loop {
                    let d = Vector3::new(rng.random_range(-room..=room), rng.random_range(-room..=room), 0.0);
                    if d.norm() <= room {
                        break d;
                    }
                };
                let q = p.q_j + d;
                assert!(
                    los::blocker(&scene.buildings, &q, &scene.ues[bob]).is_some(),
                    "UE {bob}: the UCJ at {q:?}, within the {room:.2} m room of a place hidden from him, sees him"
                );
            }
        }
    }
    assert!(hidden > 0, "no campus pair hides its UCJ from Bob");
    let tours = starts::windows::tours(&scene, &solver, 4);
    let pass = tours.iter().find(|t| t.label().ends_with(", passing")).expect("campus has a passing window tour");
    let slots = starts::make(&scene, &solver, pass).slots.expect("the passing tour flies");
    let maee = covert_twin::plan::metrics(&scene, solver.objective_over, &slots).maee;
    assert!(maee > 1e5, "{}: initial mAEE {maee} bits/J", pass.label());
    for bob in 0..scene.ues.len() {
        assert!(served_unjammed(&scene, &slots, bob), "{}: UE {bob} is never served unjammed", pass.label());
    }
}

/// Downtown's passing window tour serves UEs in slots no Willie hears (the covert cap
/// clamped at 10¹²) while Bob hears the jammer. The power block wrote those slots' rate
/// rows in the jammed form, whose ceiling M = 2·cap·G/g is then ~10¹⁵ and whose row, divided
/// by 1 + M, left the rate all but free: the program's optimum believed those UEs served
/// and starved them, and its proposal lowered the true mAEE (2.91 → 2.45 M bits/J), so the
/// block was rejected. Jamming that stays below the noise wherever p̂ may go is now counted
/// as noise: the block's proposal does not lower the start's true mAEE, and passes every
/// check.
#[test]
fn issue_32_power_block_counts_jamming_below_the_noise_as_noise() {
    let (scene, solver) = city("tests/fixtures/cities/downtown.toml");
    let tours = starts::windows::tours(&scene, &solver, 4 * starts::WINDOW_STARTS);
    let pass = tours.iter().find(|t| t.label().ends_with(", passing")).expect("downtown has a passing window tour");
    let slots = starts::make(&scene, &solver, pass).slots.expect("the passing tour flies");
    let before = covert_twin::plan::metrics(&scene, solver.objective_over, &slots).maee;
    let (proposal, _) = covert_twin::planner::blocks::power::optimise(&scene, &solver, &slots).unwrap();
    let after = covert_twin::plan::metrics(&scene, solver.objective_over, &proposal).maee;
    assert!(before > 0.0 && after >= before, "{}: the power block takes mAEE {before} to {after} bits/J", pass.label());
    assert!(verify::check_slots(&scene, &solver, &proposal).passed);
}

/// Campus's window starts keep the UCJ in a building's shadow from Bob in most slots. The
/// UCJ block's rate rows took his jamming at its free-space value there, so at the local
/// point the program's rate lay far below the tangent's zero, the rate's hypograph (f ≥ 0)
/// left no point, and every step of the block was PrimalInfeasible (10 failed solves a run,
/// in both schemes' forms). Bob hidden from the jammer now has no jamming term and the UCJ
/// stays in the shadow that hides him: the step solves, in the joint and the paper's form,
/// and every slot whose Bob was hidden from the UCJ still is.
#[test]
fn issue_32_ucj_block_solves_where_a_building_hides_bob_from_the_jammer() {
    use covert_twin::planner::blocks::trajectory;
    use covert_twin::planner::covert_cap::judged_gains;
    use covert_twin::scene::Craft;
    use covert_twin::settings::BlockForm;
    let (scene, solver) = city("scenes/campus.toml");
    let tours = starts::windows::tours(&scene, &solver, 4);
    let pass = tours.iter().find(|t| t.label().ends_with(", passing")).expect("campus has a passing window tour");
    let slots = starts::make(&scene, &solver, pass).slots.expect("the passing tour flies");
    // The slots whose Bob hears no jamming over the slot, as the planner judges them (a
    // step may drop p_a to a moved UCJ's covert cap: those count too).
    let hidden = |slots: &[covert_twin::plan::Slot]| -> Vec<usize> {
        (1..slots.len() - 1)
            .filter(|&i| judged_gains(&scene, &solver, slots, i, &slots[i].irs_phases).jam[slots[i].ue] == 0.0)
            .collect()
    };
    let before: Vec<usize> = hidden(&slots).into_iter().filter(|&i| slots[i].p_a > 0.0).collect();
    assert!(before.len() > slots.len() / 4, "campus's pass hides Bob from the UCJ in {} slots", before.len());
    for form in [BlockForm::Joint, BlockForm::Paper] {
        let solver = covert_twin::settings::SolverSettings { blocks: form, ..solver };
        let (step, _) = trajectory::sca_step(&scene, &solver, &slots, Craft::Ucj, solver.trust.initial_m)
            .unwrap_or_else(|e| panic!("{form:?}: the UCJ step at the passing tour fails: {e}"));
        let after = hidden(&step);
        let lost: Vec<&usize> = before.iter().filter(|i| !after.contains(i)).collect();
        assert!(lost.is_empty(), "{form:?}: the step shows Bob the UCJ in slots {lost:?}");
    }
}

/// Issue 34: on campus with its UEs drawn by `ues.seed` = 9 (as `docs/draws_guard.py` draws
/// them), Bob's drift factor reached 1 570 in slots where the UCJ is hidden from him for part
/// of the slot, and the power block of both window tours ended with clarabel's
/// InsufficientProgress in their first iteration: the draw lost its hidden place (1.59 M →
/// 47 k bits/J). With the factor kept within its range both iterate and keep it.
#[test]
fn issue_34_a_link_that_changes_state_within_a_slot_does_not_stall_the_power_block() {
    let text = std::fs::read_to_string(root().join("scenes/campus.toml")).unwrap();
    let start = text.find("[ues]\npositions_m = [").expect("campus lists its UEs");
    let end = start + text[start..].find("\n]\n").expect("the list ends") + 3;
    let drawn = format!(
        "{}[ues]\ncount = 5\ninner_radius_m = 100.0\nouter_radius_m = 200.0\nseed = 9\n{}",
        &text[..start],
        &text[end..]
    );
    let (scene, mut solver) = Scene::from_toml_str(&drawn, Path::new("campus_draw9.toml")).unwrap();
    solver.max_outer_iterations = 1;
    solver.objective_over = covert_twin::settings::ObjectiveOver::SlotMean;
    let plan = covert_twin::planner::plan(&scene, &solver, covert_twin::plan::Scheme::Jtcd, &mut []).unwrap();
    let windows: Vec<_> = plan.starts.iter().filter(|s| s.label.starts_with("window")).collect();
    assert!(windows.len() >= 2, "{} window tours", windows.len());
    for s in windows {
        assert!(s.error.is_none(), "{}: {:?}", s.label, s.error);
        assert!(s.maee.is_some_and(|m| m > 1e6), "{}: {:?} bits/J", s.label, s.maee);
    }
}

/// Issue 32, item 3: the detour is a move that is not local. From the circles of the hard
/// street canyon (the UAVs on the paper's circles, far from the worst UE's windows), it flies
/// both UAVs out to a window of the worst UE and back: the proposal passes every check,
/// keeps the trajectories exactly outside its stretch, serves the worst UE from a window the
/// circles never reach, and is worth more than the plan it left. Open field has no detour.
#[test]
fn issue_32_the_detour_flies_the_worst_ue_to_a_window_behind_the_buildings() {
    use covert_twin::planner::blocks::Block;
    let (scene, solver) = city("tests/fixtures/street_canyon_hard.toml");
    let slots = starts::initial_points(&scene, &solver, 1).unwrap().remove(0).slots.unwrap();
    let before = covert_twin::plan::metrics(&scene, solver.objective_over, &slots);
    let detour = covert_twin::planner::moves::Detour::default();
    let (proposal, outcome) = detour.propose(&scene, &solver, &slots).unwrap();
    let after = covert_twin::plan::metrics(&scene, solver.objective_over, &proposal);
    assert_eq!(before.maee, 0.0, "the circles serve UE {} nowhere", before.worst_ue);
    assert!(after.maee > before.maee, "{} -> {} bits/J", before.maee, after.maee);
    assert!(verify::check_slots(&scene, &solver, &proposal).passed);
    assert!(outcome.solves > 0);
    // One stretch flown anew; the trajectories exactly as they were on both sides of it (the
    // schedule and the powers are rebalanced everywhere).
    let track = |s: &covert_twin::plan::Slot| (s.q_r, s.v_r, s.q_j, s.v_j);
    let changed: Vec<usize> = (0..slots.len()).filter(|&n| track(&proposal[n]) != track(&slots[n])).collect();
    let (&first, &last) = (changed.first().unwrap(), changed.last().unwrap());
    let end = slots.len() - 1;
    for n in [0, end] {
        assert_eq!((proposal[n].q_r, proposal[n].q_j), (slots[n].q_r, slots[n].q_j), "the mission's ends stay");
    }
    assert!(last - first < end, "one stretch, not the mission");
    assert!((0..first).chain(last + 1..slots.len()).all(|n| track(&proposal[n]) == track(&slots[n])));
    // The worst UE is served there, from one of his windows.
    let windows = Windows::of(&scene, &solver);
    let worst = before.worst_ue;
    let in_window = |q: &[f64; 3]| {
        windows.of_ue[worst]
            .iter()
            .any(|&i| (windows.uirs.places[i] - Vector2::new(q[0], q[1])).norm() <= windows.step_m)
    };
    let served = (first..=last).filter(|&n| {
        let s = &proposal[n];
        s.ue == worst && covert_twin::plan::slot_rate(&scene, s) > 0.0 && in_window(&s.q_r)
    });
    assert!(served.count() > 0, "no slot serves UE {worst} from his windows");
    assert!(!slots.iter().any(|s| in_window(&s.q_r)), "the circles pass through his windows");
    assert!(covert_twin::planner::moves::applies(&scene));
    assert!(!covert_twin::planner::moves::applies(&Scene::load(&root().join("scenes/paper.toml")).unwrap().0));
}
