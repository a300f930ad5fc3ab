//! Floor plans (issue 11): the built-in buildings drive their robot along its route and keep
//! their walkers walking on a few seeds, a ROS map loads into a plan that simulates and
//! renders, and a bad map is a clear input error (exit code 2). The office floor's accuracy
//! gate (issue 26): its knowledge bases on fresh scenes.

use crate::util::{qftr, qftr_in, text};
use qftr_scenarios::builtin;
use qftr_sim::Simulation;
use std::collections::HashMap;

/// Below this body speed a walker counts as still (the label's moving threshold).
const STILL_MPS: f64 = 0.1;
/// The longest a walker may stay still, seconds.
const MAX_STILL_S: f64 = 3.0;

/// How far scenario `s`'s phases ask the robot to drive, metres.
fn driven_m(s: &qftr_scenarios::Scenario) -> f64 {
    s.sim
        .phase
        .iter()
        .map(|p| p.duration_s * p.robot_speed_mps)
        .sum()
}

/// Runs `sim` to the end: the robot's distance, the waypoints it reached, the longest any
/// walker stood still, and the deepest a torso came into a wall (metres inside its face).
fn run(sim: Simulation) -> (f64, usize, f64, f64) {
    let walls: Vec<qftr_sim::Shape2> = sim.scene().wall_shapes().collect();
    run_with(sim, |p| {
        walls
            .iter()
            .map(|w| w.distance(p).0)
            .fold(f64::INFINITY, f64::min)
    })
}

/// [`run`] with `clearance(p)` the distance from a torso's centre `p` to the walls.
fn run_with(mut sim: Simulation, clearance: impl Fn([f64; 2]) -> f64) -> (f64, usize, f64, f64) {
    let mut covered = 0.0;
    let mut last = sim.true_pose();
    let mut still_since: HashMap<u32, f64> = HashMap::new();
    let mut longest = 0.0f64;
    let mut closest = f64::INFINITY;
    while let Some(f) = sim.next_frame() {
        covered += (f.true_pose.x - last.x).hypot(f.true_pose.y - last.y);
        last = f.true_pose;
        for p in f.people.iter().filter(|p| !p.standing) {
            if p.velocity[0].hypot(p.velocity[1]) < STILL_MPS {
                let since = *still_since.entry(p.id).or_insert(f.time);
                longest = longest.max(f.time - since);
            } else {
                still_since.remove(&p.id);
            }
            closest = closest.min(clearance(p.position));
        }
    }
    (covered, sim.route().1, longest, closest)
}

#[test]
fn every_building_drives_its_route_and_keeps_its_walkers_walking() {
    let mut failures = Vec::new();
    for name in [
        "office-floor",
        "hospital-ward",
        "atrium",
        "station-concourse",
    ] {
        let s = builtin(name).expect("built-in");
        for seed in [1, 2, 3] {
            let sim = Simulation::new(&s.sim, seed).expect("builds");
            let (route, _) = sim.route();
            assert!(route.len() >= 4, "{name} seed {seed}: {route:?}");
            let (covered, reached, still, closest) = run(sim);
            let moving = driven_m(&s);
            // Turns in place and slowing for the corners cost some distance; the start counts
            // as one waypoint, so 2 is a leg driven to its end (the halls' legs are 10-20 m).
            if covered < 0.6 * moving || reached < 2 {
                failures.push(format!(
                    "{name} seed {seed}: the robot drove {covered:.1} m of {moving:.1} m and reached {reached} waypoints"
                ));
            }
            if still > MAX_STILL_S {
                failures.push(format!(
                    "{name} seed {seed}: a walker stood still {still:.1} s"
                ));
            }
            if closest < 0.15 {
                failures.push(format!(
                    "{name} seed {seed}: a torso came {closest:.2} m from a wall face"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A scenario of `scenarios/files/` on a ROS map: its path, the scenario and the map read.
fn shipped_map(
    name: &str,
) -> (
    std::path::PathBuf,
    qftr_scenarios::Scenario,
    std::sync::Arc<qftr_sim::MapRaster>,
) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = root.join("scenarios/files").join(name);
    let s = qftr_scenarios::resolve(file.to_str().unwrap()).expect("loads");
    let map = s.sim.occupancy.clone().expect("the map is read");
    (file, s, map)
}

#[test]
fn a_ros_map_is_a_plan_that_simulates_and_renders() {
    let (file, s, grid) = shipped_map("lab-map.toml");
    assert_eq!((grid.width, grid.height), (240, 160));
    let sim = Simulation::new(&s.sim, 1).expect("builds");
    let scene = sim.scene();
    // Few wall faces (rectangles from runs, specks gone), not one box per pixel.
    let occupied = grid
        .cells
        .iter()
        .filter(|c| **c == qftr_sim::Cell::Occupied)
        .count();
    assert!(
        scene.walls.len() < 200 && scene.walls.len() * 10 < occupied,
        "{} faces for {occupied} pixels",
        scene.walls.len()
    );
    let (covered, reached, _, closest) = run(sim);
    assert!(reached >= 5 && covered > 8.0, "{reached} {covered}");
    assert!(closest > 0.15, "{closest}");
    let dir = tempfile::tempdir().unwrap();
    let out = qftr_in(
        dir.path(),
        &[
            "render",
            "--scenario",
            file.to_str().unwrap(),
            "--at",
            "10",
            "--out",
            "lab.png",
        ],
    );
    assert!(out.status.success(), "{}", text(&out));
    assert!(dir.path().join("lab.png").is_file());
}

#[test]
fn a_bad_map_is_an_input_error_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let maps = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/files/maps");
    std::fs::copy(maps.join("lab.pgm"), dir.path().join("lab.pgm")).unwrap();
    let yaml = std::fs::read_to_string(maps.join("lab.yaml")).unwrap();
    for (bad, field) in [
        (
            yaml.replace("free_thresh: 0.196", "free_thresh: 0.8"),
            "free_thresh",
        ),
        (yaml.replace("image: lab.pgm", "image: gone.pgm"), "image"),
        (yaml.replace("resolution: 0.05", "resolution: [1"), "line"),
    ] {
        std::fs::write(dir.path().join("floor.yaml"), bad).unwrap();
        std::fs::write(
            dir.path().join("s.toml"),
            "[map]\nfile = \"floor.yaml\"\n[[waypoint]]\nx_m = -0.5\ny_m = 0.5\n",
        )
        .unwrap();
        let out = qftr_in(
            dir.path(),
            &["simulate", "--scenario", "s.toml", "--out", "o"],
        );
        let t = text(&out);
        assert_eq!(out.status.code(), Some(2), "{t}");
        assert!(
            t.contains("s.toml:2") && t.contains("floor.yaml") && t.contains(field),
            "{field}: {t}"
        );
    }
    // A start in a wall is named too.
    let (_d, out) = qftr(&["scenarios", "--keys"]);
    assert!(text(&out).contains("waypoint[].x_m"), "{}", text(&out));
}

#[test]
fn mix_draws_a_world_per_seed_and_each_simulates() {
    let s = builtin("mix").expect("built-in");
    let mut kinds = std::collections::BTreeSet::new();
    for seed in 1..=6 {
        let mut sim = Simulation::new(&s.sim, seed).expect("builds");
        let cfg = sim.config().clone();
        assert_eq!(
            cfg.building.kind == qftr_sim::BuildingKind::None,
            sim.route().0.is_empty()
        );
        kinds.insert(format!("{:?}", cfg.building.kind));
        // The same seed draws the same world; the rig's heights stay within 5 cm.
        assert_eq!(Simulation::new(&s.sim, seed).unwrap().config(), &cfg);
        for (a, b) in cfg.rig.iter().zip(&s.sim.rig) {
            assert!((a.height_m - b.height_m).abs() <= 0.05 + 1e-12);
        }
        let mut frames = 0;
        while sim.time() < 8.0 && sim.next_frame().is_some() {
            frames += 1;
        }
        assert!(frames >= 79, "{seed}: {frames}");
    }
    assert!(kinds.len() >= 3, "{kinds:?}");
}

/// `simulate` of a `mix` seed writes the sensors that seed drew (heights, noise) into the
/// CARMEN header and the manifest alike, not the file's.
#[test]
fn mix_datasets_record_the_drawn_sensors() {
    let s = builtin("mix").expect("built-in");
    let seed = 2;
    let drawn = Simulation::new(&s.sim, seed)
        .expect("builds")
        .config()
        .clone();
    assert!(
        drawn
            .rig
            .iter()
            .zip(&s.sim.rig)
            .any(|(a, b)| a.height_m != b.height_m),
        "seed {seed} draws no other height"
    );
    let (dir, out) = qftr(&[
        "simulate",
        "--scenario",
        "mix",
        "--seed",
        "2",
        "--out",
        "d",
        "--quiet",
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let clf = std::fs::read_to_string(dir.path().join("d/scans.clf")).expect("scans.clf");
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("d/manifest.json")).expect("manifest"),
    )
    .expect("manifest.json");
    for (k, r) in drawn.rig.iter().enumerate() {
        let line = clf
            .lines()
            .find(|l| l.starts_with(&format!("# ROBOTLASER{}:", k + 1)))
            .expect("a header line per laser");
        assert!(line.contains(&format!(" height {} ", r.height_m)), "{line}");
        let h = manifest["rig"][k]["mount"]["height"]
            .as_f64()
            .expect("height");
        assert_eq!(h, r.height_m);
    }
}

/// [`run`] on a map: the nearest a torso's centre came to an occupied cell of `map` (those
/// within 0.3 m are looked at).
fn run_on_map(sim: Simulation, map: &qftr_sim::MapRaster) -> (f64, usize, f64, f64) {
    let r = map.resolution;
    let k = (0.3 / r).ceil() as i64;
    run_with(sim, |p| {
        let (ci, cj) = (
            ((p[0] - map.origin[0]) / r).floor() as i64,
            ((p[1] - map.origin[1]) / r).floor() as i64,
        );
        let mut closest = f64::INFINITY;
        for j in (cj - k).max(0)..=(cj + k).min(map.height as i64 - 1) {
            for i in (ci - k).max(0)..=(ci + k).min(map.width as i64 - 1) {
                if map.cells[j as usize * map.width + i as usize] == qftr_sim::Cell::Occupied {
                    let cell = qftr_sim::Shape2::Box {
                        center: [
                            map.origin[0] + (i as f64 + 0.5) * r,
                            map.origin[1] + (j as f64 + 0.5) * r,
                        ],
                        half: [r / 2.0, r / 2.0],
                        yaw: 0.0,
                    };
                    closest = closest.min(cell.distance(p).0);
                }
            }
        }
        closest
    })
}

/// Scenario `s` on a map (seed 1): the robot drives 60 % of its route's distance and reaches a
/// waypoint, no walker stands still for more than [`MAX_STILL_S`], and no torso comes within
/// 0.15 m of an occupied cell of `walls`.
fn drives_among_walkers(s: &qftr_scenarios::Scenario, walls: &qftr_sim::MapRaster) {
    let sim = Simulation::new(&s.sim, 1).expect("builds");
    let moving = driven_m(s);
    let (covered, reached, still, closest) = run_on_map(sim, walls);
    assert!(
        covered > 0.6 * moving && reached >= 2,
        "{covered:.1} of {moving:.1} m, {reached} waypoints"
    );
    assert!(still <= MAX_STILL_S, "a walker stood still {still:.1} s");
    assert!(
        closest > 0.15,
        "a torso came {closest:.2} m from an occupied cell"
    );
}

/// `qftr map` draws a generated building as a SLAM-like ROS map (the same bytes every time),
/// with a scenario on it that drives the building's route among walkers who keep out of the
/// map's walls; bad flags are input errors.
#[test]
fn a_building_becomes_a_slam_map_that_simulates() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for out in ["m", "again"] {
        let o = qftr_in(
            d,
            &[
                "map",
                "--scenario",
                "office-floor",
                "--seed",
                "2",
                "--out",
                out,
            ],
        );
        assert!(o.status.success(), "{}", text(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains("occupied"));
    }
    for f in ["map.yaml", "map.png", "scenario.toml"] {
        assert_eq!(
            std::fs::read(d.join("m").join(f)).unwrap(),
            std::fs::read(d.join("again").join(f)).unwrap(),
            "{f}"
        );
    }
    let map = qftr_scenarios::read_map(&d.join("m/map.yaml")).expect("a ROS map");
    // office-floor is 36 x 14 m: 0.05 m cells and a metre of unknown around it.
    assert!(
        (760..=800).contains(&map.width) && (320..=360).contains(&map.height),
        "{} x {}",
        map.width,
        map.height
    );
    let count = |c| map.cells.iter().filter(|x| **x == c).count();
    assert!(count(qftr_sim::Cell::Occupied) > 5_000 && count(qftr_sim::Cell::Unknown) > 20_000);
    let s = qftr_scenarios::resolve(d.join("m/scenario.toml").to_str().unwrap()).expect("loads");
    assert!(s.sim.occupancy.is_some());
    // The walls the simulation has: the map cleaned of its specks (`map.speck_m2`).
    drives_among_walkers(&s, &map.cleaned(s.sim.map.speck_m2, s.sim.map.close_m));
    for bad in [
        vec![
            "map",
            "--scenario",
            "office-floor",
            "--resolution",
            "0",
            "--out",
            "x",
        ],
        vec![
            "map",
            "--scenario",
            "office-floor",
            "--roughness",
            "2",
            "--out",
            "x",
        ],
        vec!["map", "--scenario", "paper-hall", "--out", "x"],
    ] {
        let o = qftr_in(d, &bad);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", text(&o));
        assert!(!d.join("x").exists());
    }
}

/// The shipped SLAM-like map of a 60 x 60 m office floor (every speck kept) with 30 people:
/// the robot drives its route, walkers walk and keep out of the walls.
#[test]
fn the_large_office_map_drives_its_route_among_thirty_walkers() {
    let (_, s, map) = shipped_map("office-60x60-map.toml");
    assert_eq!((map.width, map.height), (1251, 1251));
    assert_eq!(
        Simulation::new(&s.sim, 1).expect("builds").people().len(),
        30
    );
    drives_among_walkers(&s, &map.cleaned(0.0, s.sim.map.close_m));
}

/// `office-floor` trained with GA seeds 1-3 and tested on fresh scenes 1001-1003: mean pattern
/// F1 at least 0.965 (measured 0.978; 0.957 with every local minimum a candidate, the built-in
/// before `perception.min_width_m = 0.06`).
#[test]
fn the_office_floor_learns_people_among_chair_legs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut f1 = Vec::new();
    for ga in ["1", "2", "3"] {
        let kb = format!("kb{ga}.json");
        let o = qftr_in(
            d,
            &[
                "train",
                "--scenario",
                "office-floor",
                "--seed",
                ga,
                "--out",
                &kb,
                "--quiet",
            ],
        );
        assert!(o.status.success(), "{}", text(&o));
        for fresh in ["1001", "1002", "1003"] {
            let o = qftr_in(
                d,
                &[
                    "eval",
                    "--kb",
                    &kb,
                    "--scenario",
                    "office-floor",
                    "--seed",
                    fresh,
                    "--json",
                ],
            );
            assert!(o.status.success(), "{}", text(&o));
            let r: serde_json::Value = serde_json::from_slice(&o.stdout).expect("eval --json");
            let v = r
                .pointer("/test_detection/f1")
                .and_then(|v| v.as_f64())
                .expect("test_detection.f1");
            f1.push(v);
        }
    }
    let mean = f1.iter().sum::<f64>() / f1.len() as f64;
    assert!(
        mean >= 0.965,
        "office-floor fresh-scene pattern F1 {mean:.4} fell below 0.965 (measured 0.978): {f1:?}"
    );
}
