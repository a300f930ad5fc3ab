//! `qftr convert`: a ROS 1 bag or an MCAP file (or a CARMEN log) to a CARMEN log, the way the
//! shared recording's `scans.clf` was made (laser and robot poses at the scan's time from the
//! odometry, interpolated; `ODOM` lines for the odometry), and with `--truth-topic` the bag's
//! annotated people to `truth.csv` (`scan_index,timestamp,person_id,x,y`). Both files are
//! written atomically.

use super::recording::LogArgs;
use super::{CmdResult, InputError, Outcome};
use qftr_core::scan::{LaserScan, is_error_value};
use qftr_scenarios::formats::carmen::CarmenWriter;
use qftr_scenarios::recordings::LaserLog;
use qftr_scenarios::recordings::{LogFormat, RecordedPerson, format_of};
use std::path::{Path, PathBuf};

/// Arguments of `qftr convert`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The recording: a ROS 1 bag, an MCAP file or a CARMEN log.
    #[arg(value_name = "IN")]
    pub input: PathBuf,
    /// The CARMEN log to write.
    #[arg(long, value_name = "OUT.clf")]
    pub out: PathBuf,
    #[command(flatten)]
    pub log: LogArgs,
    /// A bag's annotation topic (`leg_tracker/Person`): write its people to `--truth-out`.
    #[arg(long, value_name = "TOPIC")]
    pub truth_topic: Option<String>,
    /// Where `--truth-topic` writes (default: `truth.csv` beside `--out`).
    #[arg(long, value_name = "truth.csv", requires = "truth_topic")]
    pub truth_out: Option<PathBuf>,
}

/// The scan with CARMEN's conventions for REP 117's special values: a scanner's error value
/// (a finite reading in `[0, range_min)`, see `qftr_core::scan::ErrorValues`) is written 0, a
/// reading that tells nothing (NaN, `-inf`, a negative range) is written -1, one that is no
/// return (`+inf`, at or beyond `range_max`) is written `range_max`; read back, each has the
/// meaning it had in the source, whatever `perception.error_values` says.
pub fn carmen_ranges(scan: &LaserScan) -> LaserScan {
    let mut s = scan.clone();
    for r in &mut s.ranges {
        if is_error_value(*r, scan.range_min) {
            *r = 0.0;
        } else if r.is_nan() || *r < 0.0 {
            *r = -1.0;
        } else if *r >= scan.range_max {
            *r = scan.range_max;
        }
    }
    s
}

/// The CARMEN text of `log`: `ODOM` and `ROBOTLASERk` lines in time order (an `ODOM` before a
/// scan of the same time).
pub fn carmen_text(log: &LaserLog, source: &str) -> std::io::Result<Vec<u8>> {
    let mut w = CarmenWriter::new(Vec::new());
    w.comment(&format!(
        "CARMEN log converted by qftr convert from {source}\n\
         ROBOTLASER1: laser and robot poses in the odometry frame at the scan's time \
         (odometry interpolated); a range of 0 is the scanner's error value, a negative range an \
         invalid reading, a range equal to max_range is no return (REP 117)"
    ))?;
    let (mut i, mut j) = (0, 0);
    while i < log.odom.len() || j < log.lasers.len() {
        let odom_first = match (log.odom.get(i), log.lasers.get(j)) {
            (Some(o), Some(l)) => o.timestamp <= l.scan.timestamp,
            (Some(_), None) => true,
            _ => false,
        };
        if odom_first {
            let o = &log.odom[i];
            w.odom(o.pose, o.tv, o.rv, o.timestamp)?;
            i += 1;
        } else {
            let m = &log.lasers[j];
            w.robot_laser(
                &carmen_ranges(&m.scan),
                m.robot_pose,
                m.laser_pose,
                0.0,
                m.tv,
                m.rv,
            )?;
            j += 1;
        }
    }
    w.into_inner()
}

/// `truth.csv` of annotated people: each person goes to the last scan the recorder had
/// received (`received[k]`, log times of the log's scans in order) at or before its message's
/// time, as the annotation tool saw it; people before the first scan are dropped and counted.
pub fn truth_csv(log: &LaserLog, received: &[f64], people: &[RecordedPerson]) -> (String, usize) {
    let stamps: Vec<f64> = log.lasers.iter().map(|m| m.scan.timestamp).collect();
    let mut people: Vec<&RecordedPerson> = people.iter().collect();
    people.sort_by(|a, b| a.time.total_cmp(&b.time));
    let mut text = String::from("scan_index,timestamp,person_id,x,y\n");
    let mut dropped = 0;
    for p in people {
        let k = received.partition_point(|&t| t <= p.time);
        if k == 0 {
            dropped += 1;
            continue;
        }
        text.push_str(&format!(
            "{},{:.6},{},{:.4},{:.4}\n",
            k - 1,
            stamps[k - 1],
            p.id,
            p.x,
            p.y
        ));
    }
    (text, dropped)
}

fn write(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    qftr_bench::atomic::write_atomic(path, bytes)?;
    Ok(())
}

/// Runs `qftr convert`.
pub fn run(args: Args) -> CmdResult {
    let log = super::recording::read_log(&args.input, &args.log)?;
    let source = args.input.file_name().map_or_else(
        || args.input.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let text = carmen_text(&log, &source)?;
    write(&args.out, &text)?;
    let first = &log.lasers[0];
    let mount = first.robot_pose.inverse().compose(&first.laser_pose);
    println!(
        "{}: {} scans, {} odometry messages; laser at ({:.3}, {:.3}) m, {:.2} deg on the robot",
        args.input.display(),
        log.lasers.len(),
        log.odom.len(),
        mount.x,
        mount.y,
        mount.theta.to_degrees()
    );
    println!("wrote {}", args.out.display());
    if let Some(topic) = &args.truth_topic {
        let rec = match format_of(&args.input).map_err(|e| InputError(e.to_string()))? {
            LogFormat::Bag => qftr_scenarios::recordings::bag::read_bag(&args.input),
            LogFormat::Mcap => qftr_scenarios::recordings::mcap_in::read_mcap(&args.input),
            LogFormat::Carmen => {
                return Err(InputError(format!(
                    "--truth-topic: {} is a CARMEN log, which has no topics",
                    args.input.display()
                ))
                .into());
            }
        }
        .map_err(|e| InputError(e.to_string()))?;
        let Some(people) = rec.people.get(topic) else {
            let have: Vec<String> = rec
                .topics
                .iter()
                .map(|(t, (ty, _))| format!("{t} ({ty})"))
                .collect();
            return Err(InputError(format!(
                "{}: no annotation topic `{topic}` of leg_tracker/Person messages (topics: {})",
                args.input.display(),
                have.join(", ")
            ))
            .into());
        };
        let (_, scans) = qftr_scenarios::recordings::chosen_scans(&rec, &args.log.options())
            .map_err(|e| InputError(e.to_string()))?;
        let received: Vec<f64> = scans.iter().map(|s| s.1.log_time).collect();
        let (csv, dropped) = truth_csv(&log, &received, people);
        let out = args
            .truth_out
            .clone()
            .unwrap_or_else(|| args.out.parent().unwrap_or(Path::new("")).join("truth.csv"));
        write(&out, csv.as_bytes())?;
        println!(
            "wrote {}: {} annotations{}",
            out.display(),
            people.len() - dropped,
            if dropped > 0 {
                format!(" ({dropped} before the first scan dropped)")
            } else {
                String::new()
            }
        );
    }
    Ok(Outcome::Ok)
}
