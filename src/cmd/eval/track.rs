//! `qftr eval --track`: CLEAR-MOT of the tracks on a real log (`--log --truth`, the Leigh et
//! al. benchmark's protocol, and again on the people walking) or on a simulated scenario
//! against the true identities ([`qftr_bench::tracking`]).

use super::Args;
use crate::cmd::common::{
    perception_for, person_sim_error, resolve_scenario, warn_if_other_perception,
};
use crate::cmd::track::{read_tracker, track_log};
use crate::cmd::{CmdResult, InputError, Outcome};
use qftr_bench::clear_mot::{ClearMot, ClearMotScorer, Labelled};
use qftr_bench::moving_people::{MOVING_MPS, classify};
use qftr_bench::person::Window;
use qftr_bench::truth::parse_truth_ids;
use qftr_core::method::KnowledgeBase;
use qftr_core::track::TrackerParams;
use serde::Serialize;

/// `qftr eval --track --json`.
#[derive(Serialize)]
struct TrackReport<'a> {
    kb: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    log: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    truth: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    scenario: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    seed: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    window_deg: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    track_recall: Option<f64>,
    tracker: &'a TrackerParams,
    clear_mot: &'a ClearMot,
    /// With `--log --truth`: CLEAR-MOT on the people who walk, those standing "don't care"
    /// (`qftr_bench::moving_people`).
    #[serde(skip_serializing_if = "Option::is_none")]
    clear_mot_moving: Option<&'a ClearMot>,
}

fn print_clear_mot(what: &str, c: &ClearMot) {
    println!("{what}");
    print_clear_mot_row(c);
    println!(
        "published (Leigh et al. 2015, moving robot, parts 1 and 2, 645 objects): leg_tracker MOTA 10.2 % (163 correct, 2 ID switches, 480 misses, 97 fp); ROS leg_detector MOTA -22.5 % (149, 15, 481, 294)"
    );
}

/// Prints the one-line CLEAR-MOT summary (MOTA, MOTP and the counts) of `c`.
fn print_clear_mot_row(c: &ClearMot) {
    println!(
        "CLEAR-MOT: MOTA {:.1} %  MOTP {:.3} m  correct {}  ID switches {}  misses {}  false positives {}  objects {}",
        100.0 * c.mota,
        c.motp_m,
        c.correct,
        c.id_switches,
        c.misses,
        c.fp,
        c.objects
    );
}

/// `qftr eval --track`: CLEAR-MOT on `--log --truth` or on `--scenario`.
pub fn eval_track(args: &Args, kb: &KnowledgeBase) -> CmdResult {
    let tp = read_tracker(args.tracker.as_deref(), kb.target)?;
    if let (Some(log_path), Some(truth_path)) = (&args.log, &args.truth) {
        let text = std::fs::read_to_string(truth_path)
            .map_err(|e| InputError(format!("cannot read {}: {e}", truth_path.display())))?;
        let truth = parse_truth_ids(&text, &truth_path.display().to_string())
            .map_err(|e| InputError(e.to_string()))?;
        let (lo, hi) = super::window_deg(args)?;
        let window = Window {
            min: lo.to_radians(),
            max: hi.to_radians(),
        };
        let mut params = perception_for(kb, args.perception.as_deref())?;
        let log = crate::cmd::recording::read_log(log_path, &args.input)?;
        crate::cmd::odometry::apply(args.odometry, &log, log_path, &mut params);
        let past: usize = truth.range(log.lasers.len()..).map(|(_, p)| p.len()).sum();
        if past > 0 {
            eprintln!(
                "warning: {past} annotation(s) of {} name scans past the end of {}; they are not scored",
                truth_path.display(),
                log_path.display()
            );
        }
        let run = track_log(kb, &log, log_path, params, &tp)?;
        let times: Vec<f64> = log.lasers.iter().map(|m| m.scan.timestamp).collect();
        let poses: Vec<_> = log.lasers.iter().map(|m| m.laser_pose).collect();
        let classed = classify(&truth, &times, &poses);
        let mut scorer = ClearMotScorer::new();
        let mut walking = ClearMotScorer::new();
        for s in &run.scans {
            let tracks: Vec<Labelled> = s
                .tracks
                .iter()
                .map(|t| Labelled {
                    id: t.id,
                    xy: t.laser_xy,
                })
                .collect();
            let people = truth.get(&s.scan).map_or(&[][..], Vec::as_slice);
            scorer.scan(&tracks, people, Some(window));
            let standing: Vec<bool> = classed
                .get(&s.scan)
                .map_or_else(Vec::new, |v| v.iter().map(|c| !c.moving()).collect());
            walking.scan_ignoring(&tracks, people, &standing, Some(window));
        }
        let c = scorer.figures();
        let w = walking.figures();
        if args.json {
            let r = TrackReport {
                kb: args.kb.display().to_string(),
                log: Some(log_path.display().to_string()),
                truth: Some(truth_path.display().to_string()),
                scenario: None,
                seed: None,
                window_deg: Some([lo, hi]),
                track_recall: None,
                tracker: &tp,
                clear_mot: &c,
                clear_mot_moving: Some(&w),
            };
            println!("{}", serde_json::to_string_pretty(&r)?);
        } else {
            print_clear_mot(
                &format!(
                    "{} on {} ({} laser messages, bearings {lo}..{hi} degrees), tracked:",
                    args.kb.display(),
                    log_path.display(),
                    run.scans.len()
                ),
                &c,
            );
            println!("on the people walking (> {MOVING_MPS} m/s; those standing do not count):");
            print_clear_mot_row(&w);
        }
        return Ok(Outcome::Ok);
    }
    let Some(name) = args.scenario.as_deref() else {
        return Err(InputError("--track needs --log and --truth, or --scenario".into()).into());
    };
    // The people scored are those of the target (with `people`, the people standing too).
    let mut scen = resolve_scenario(name)?;
    scen.dataset.target = args.target.get().unwrap_or(kb.target);
    let seed = args.seed.unwrap_or(scen.seed);
    warn_if_other_perception(kb, &scen.perception, &format!("`{}`", scen.name));
    let t =
        qftr_bench::tracking::track_simulation(&scen, seed, kb, &tp).map_err(person_sim_error)?;
    if args.json {
        let r = TrackReport {
            kb: args.kb.display().to_string(),
            log: None,
            truth: None,
            scenario: Some(scen.name.clone()),
            seed: Some(seed),
            window_deg: None,
            track_recall: Some(t.track_recall),
            tracker: &tp,
            clear_mot: &t.clear_mot,
            clear_mot_moving: None,
        };
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!(
            "{} on `{}` (seed {seed}, {} frames), tracked against the true identities: track recall {:.3}",
            args.kb.display(),
            scen.name,
            t.frames,
            t.track_recall
        );
        print_clear_mot_row(&t.clear_mot);
    }
    Ok(Outcome::Ok)
}
