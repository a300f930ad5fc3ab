//! `qftr render`: a picture of a scenario at one instant: the hall, clutter, people and their
//! legs, the robot, every beam of the lasers sampled then, and (with `--kb`) the detections.

use super::common::{read_kb, resolve_scenario, scenario_error};
use super::{CmdResult, InputError, Outcome};
use qftr_bench::plots::{BeamFigure, PersonFigure, SceneFigure, scene_png};
use qftr_core::perception::Perception;
use qftr_core::scan::{Reading, classify_range};
use qftr_scenarios::ScenarioError;
use qftr_sim::Shape2;
use qftr_sim::Simulation;
use std::path::PathBuf;

/// Arguments of `qftr render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scenario (built-in name or TOML file).
    #[arg(long, value_name = "S")]
    pub scenario: String,
    /// Seed of the simulation (default: the scenario's).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Simulated time of the picture, seconds (the first laser sample at or after it).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub at: f64,
    /// The PNG to write.
    #[arg(long, value_name = "FIG.png")]
    pub out: PathBuf,
    /// Run this knowledge base from the start to the instant and mark its detections.
    #[arg(long, value_name = "KB.json")]
    pub kb: Option<PathBuf>,
}

/// An outline of a static shape as a polygon (a circle with 24 sides).
fn outline(shape: &Shape2) -> Vec<[f64; 2]> {
    match *shape {
        Shape2::Circle { center, radius } => (0..24)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 24.0;
                [center[0] + radius * a.cos(), center[1] + radius * a.sin()]
            })
            .collect(),
        Shape2::Box { center, half, yaw } => {
            let (s, c) = yaw.sin_cos();
            [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
                .iter()
                .map(|[u, v]| {
                    let (dx, dy) = (u * half[0], v * half[1]);
                    [center[0] + c * dx - s * dy, center[1] + s * dx + c * dy]
                })
                .collect()
        }
        // A thin wall piece: the segment, drawn as a sliver.
        Shape2::Segment { a, b } => vec![a, b, a],
    }
}

/// Runs `qftr render`.
pub fn run(args: Args) -> CmdResult {
    let scen = resolve_scenario(&args.scenario)?;
    let seed = args.seed.unwrap_or(scen.seed);
    let duration = scen.sim.duration_s();
    if !(args.at.is_finite() && args.at >= 0.0 && args.at <= duration) {
        return Err(InputError(format!(
            "--at: `{}` runs from 0 to {duration} s, got {}",
            scen.name, args.at
        ))
        .into());
    }
    if args
        .out
        .extension()
        .is_none_or(|e| !e.eq_ignore_ascii_case("png"))
    {
        return Err(InputError(format!("--out: a .png file, got {}", args.out.display())).into());
    }
    let kb = args.kb.as_deref().map(read_kb).transpose()?;
    let mut sim =
        Simulation::new(&scen.sim, seed).map_err(|e| scenario_error(ScenarioError::from(e)))?;
    let rig = sim.rig();
    // The knowledge base's perception settings, or the scenario's when it records none.
    let mut perception = match &kb {
        Some(kb) => {
            let params = kb
                .perception
                .clone()
                .unwrap_or_else(|| scen.perception.clone());
            Some(Perception::new(params, &rig)?)
        }
        None => None,
    };
    let mut last = None;
    while let Some(frame) = sim.next_frame() {
        if let Some(p) = perception.as_mut() {
            p.update(&frame.scans, frame.odom)?;
        }
        let reached = frame.time >= args.at;
        last = Some(frame);
        if reached {
            break;
        }
    }
    let frame = last.ok_or_else(|| InputError(format!("`{}` has no laser sample", scen.name)))?;
    let scene = sim.scene();
    // What to draw: the hall, or a floor plan's walls wherever they lie.
    let bounds =
        scene
            .walls
            .iter()
            .flatten()
            .fold([0.0f64, 0.0, scene.length_m, scene.width_m], |b, p| {
                [
                    b[0].min(p[0]),
                    b[1].min(p[1]),
                    b[2].max(p[0]),
                    b[3].max(p[1]),
                ]
            });
    let mut beams = Vec::new();
    for scan in &frame.scans {
        let Some(mount) = rig.get(scan.laser) else {
            continue;
        };
        let pose = frame.true_pose.compose(&mount.pose());
        for (i, &r) in scan.ranges.iter().enumerate() {
            let (range, hit) = match classify_range(r, scan.range_min, scan.range_max) {
                Reading::Hit(r) => (r as f64, true),
                Reading::NoReturn => (scan.range_max as f64, false),
                Reading::Invalid => continue,
            };
            let a = pose.theta + scan.angle(i);
            beams.push(BeamFigure {
                origin: [pose.x, pose.y],
                end: [pose.x + range * a.cos(), pose.y + range * a.sin()],
                laser: scan.laser,
                hit,
            });
        }
    }
    // Detections are in the odometry frame: back to the world through the true pose.
    let odom_to_world = frame.true_pose.compose(&frame.odom.inverse());
    let detections: Vec<[f64; 2]> = match (&kb, perception.as_mut()) {
        (Some(kb), Some(p)) => p
            .patterns()
            .iter()
            .filter(|q| kb.is_moving(q))
            .map(|q| odom_to_world.transform_point(q.odom_xy))
            .collect(),
        _ => Vec::new(),
    };
    let people: Vec<PersonFigure> = frame
        .people
        .iter()
        .map(|p| PersonFigure {
            position: p.position,
            standing: p.standing,
            // The cross-sections at the first laser's height.
            legs: p
                .legs
                .iter()
                .filter(|l| l.laser == 0)
                .map(|l| (l.position, l.radius))
                .collect(),
        })
        .collect();
    let fig = SceneFigure {
        title: format!(
            "{} (seed {seed}) at {:.2} s: {} people, {} beams{}",
            scen.name,
            frame.time,
            people.len(),
            beams.len(),
            if kb.is_some() {
                format!(", {} detections (red)", detections.len())
            } else {
                String::new()
            }
        ),
        size: [bounds[2] - bounds[0], bounds[3] - bounds[1]],
        origin: [bounds[0], bounds[1]],
        walls: scene.walls.clone(),
        objects: scene
            .objects
            .iter()
            .map(|o| outline(&o.footprint))
            // Trolleys and cases with their people.
            .chain(
                frame
                    .people
                    .iter()
                    .filter_map(|p| p.carried)
                    .map(|c| outline(&c.shape)),
            )
            .collect(),
        people,
        robot: [frame.true_pose.x, frame.true_pose.y, frame.true_pose.theta],
        beams,
        detections,
    };
    scene_png(&args.out, &fig)?;
    println!(
        "`{}` (seed {seed}) at {:.2} s: {} people, robot at ({:.2}, {:.2}){}; wrote {}",
        scen.name,
        frame.time,
        fig.people.len(),
        frame.true_pose.x,
        frame.true_pose.y,
        if kb.is_some() {
            format!(", {} detections", fig.detections.len())
        } else {
            String::new()
        },
        args.out.display()
    );
    Ok(Outcome::Ok)
}
