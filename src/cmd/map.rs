//! `qftr map`: a scenario's floor plan as a ROS map (`map.yaml`, `map.png`) with the noise of a
//! SLAM map, and a scenario on that map (`scenario.toml`: the base's crowd, robot and laser on
//! the map's walls, along the plan's route). A generated building becomes the kind of map a
//! robot team builds, to stress the simulator with, or to hand to tools that read ROS maps.

use super::common::{resolve_scenario, scenario_error};
use super::{CmdResult, InputError, Outcome};
use qftr_scenarios::ScenarioError;
use qftr_scenarios::write_map;
use qftr_sim::map_of_scene::SlamNoise;
use qftr_sim::{Cell, MapRaster, Simulation};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `qftr map`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scenario whose plan to draw (built-in name or TOML file).
    #[arg(long, value_name = "S")]
    pub scenario: String,
    /// Seed of the plan (default: the scenario's); also the noise's.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Side of a map cell, metres.
    #[arg(long, value_name = "M", default_value_t = 0.05)]
    pub resolution: f64,
    /// Height of the cut through the furniture, metres (default: the first laser's).
    #[arg(long, value_name = "M")]
    pub height: Option<f64>,
    /// Probability that a free cell beside a wall is drawn occupied (rough wall edges).
    #[arg(long, value_name = "P", default_value_t = SlamNoise::default().roughness)]
    pub roughness: f64,
    /// Gaps broken through the walls, per 10 m of wall.
    #[arg(long, value_name = "N", default_value_t = SlamNoise::default().wall_gaps_per_10m)]
    pub wall_gaps_per_10m: f64,
    /// Occupied specks in free space, per square metre.
    #[arg(long, value_name = "N", default_value_t = SlamNoise::default().speckle_per_m2)]
    pub speckle_per_m2: f64,
    /// The folder to write (`map.yaml`, `map.png`, `scenario.toml`).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Unknown space drawn around the plan, metres.
const MARGIN_M: f64 = 1.0;
/// Half width of the strip along the route kept free of noise, metres.
const ROUTE_CLEAR_M: f64 = 0.6;

/// Runs `qftr map`.
pub fn run(args: Args) -> CmdResult {
    if !(args.resolution.is_finite() && (0.01..=1.0).contains(&args.resolution)) {
        return Err(InputError(format!(
            "--resolution: from 0.01 to 1 m per cell, got {}",
            args.resolution
        ))
        .into());
    }
    for (v, flag, hi) in [
        (args.roughness, "--roughness", 1.0),
        (args.wall_gaps_per_10m, "--wall-gaps-per-10m", 100.0),
        (args.speckle_per_m2, "--speckle-per-m2", 100.0),
    ] {
        if !(v.is_finite() && (0.0..=hi).contains(&v)) {
            return Err(InputError(format!("{flag}: from 0 to {hi}, got {v}")).into());
        }
    }
    let scen = resolve_scenario(&args.scenario)?;
    let seed = args.seed.unwrap_or(scen.seed);
    let sim =
        Simulation::new(&scen.sim, seed).map_err(|e| scenario_error(ScenarioError::from(e)))?;
    let height = match args.height {
        Some(h) if h.is_finite() && h > 0.0 && h <= 3.0 => h,
        Some(h) => {
            return Err(InputError(format!("--height: from 0 to 3 m, got {h}")).into());
        }
        None => scen.sim.rig.first().map_or(0.3, |r| r.height_m),
    };
    let scene = sim.scene();
    let (route, _) = sim.route();
    if route.is_empty() {
        return Err(InputError(format!(
            "--scenario: `{}` has no route (a hall): a map needs a plan, a building or a map",
            scen.name
        ))
        .into());
    }
    let clean = MapRaster::of_scene(&scene, height, args.resolution, MARGIN_M);
    if (clean.width as u64) * (clean.height as u64) > 4_000_000 {
        return Err(InputError(format!(
            "--resolution: {} x {} cells, more than a map may have (4 million); a coarser one",
            clean.width, clean.height
        ))
        .into());
    }
    let noise = SlamNoise {
        roughness: args.roughness,
        wall_gaps_per_10m: args.wall_gaps_per_10m,
        speckle_per_m2: args.speckle_per_m2,
    };
    // The robot mapped along its route: no noise where it drove.
    let raster = clean
        .with_slam_noise(&noise, seed)
        .restored_along(&clean, &route, ROUTE_CLEAR_M);
    let staged = qftr_scenarios::StagedDir::new(&args.out, "map.yaml").map_err(scenario_error)?;
    write_map(&raster, staged.path(), "map").map_err(|e| anyhow::anyhow!("{e}"))?;
    let toml = scenario_toml(&args, &scen.name, seed, &route);
    let path = staged.path().join("scenario.toml");
    std::fs::write(&path, toml).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let out = staged.commit().map_err(scenario_error)?;
    let m2 = raster.resolution * raster.resolution;
    println!(
        "{}: {} x {} cells of {} m ({:.1} x {:.1} m): {} occupied, {:.0} m^2 free, {:.0} m^2 unknown; the route has {} waypoints",
        out.display(),
        raster.width,
        raster.height,
        raster.resolution,
        raster.width as f64 * raster.resolution,
        raster.height as f64 * raster.resolution,
        raster.count(Cell::Occupied),
        raster.count(Cell::Free) as f64 * m2,
        raster.count(Cell::Unknown) as f64 * m2,
        route.len()
    );
    Ok(Outcome::Ok)
}

/// The scenario on the map: the base with its plan replaced by the map and its route.
fn scenario_toml(args: &Args, name: &str, seed: u64, route: &[[f64; 2]]) -> String {
    // A built-in is extended by name, a file by its absolute path.
    let base = match std::fs::canonicalize(&args.scenario) {
        Ok(p) if p.is_file() => p.display().to_string(),
        _ => name.to_string(),
    };
    let mut t = String::new();
    let _ = writeln!(
        t,
        "# Written by `qftr map --scenario {} --seed {seed} --resolution {} --roughness {} --wall-gaps-per-10m {} --speckle-per-m2 {}`:",
        args.scenario, args.resolution, args.roughness, args.wall_gaps_per_10m, args.speckle_per_m2
    );
    let _ = writeln!(
        t,
        "# the plan of `{name}` (seed {seed}) as a ROS map with SLAM noise, and its route."
    );
    let _ = writeln!(t, "extends = {base:?}");
    let _ = writeln!(
        t,
        "description = \"the plan of {name} (seed {seed}) as a ROS map with SLAM noise\""
    );
    let _ = writeln!(
        t,
        "\n[building]\nkind = \"none\"\n\n[map]\nfile = \"map.yaml\""
    );
    for p in route {
        let _ = writeln!(t, "\n[[waypoint]]\nx_m = {:.3}\ny_m = {:.3}", p[0], p[1]);
    }
    t
}
