//! `qftr live`: detect and track people as scans arrive, from a running robot (`--ros2`: a ROS
//! 2 node) or from a recording played at its own timing (`--log FILE [--rate R]`), publishing
//! to ROS 2 and/or printing JSON Lines. When the detector falls behind, the oldest waiting
//! scans are dropped (the reader never blocks) and counted; bad scans and gaps are counted;
//! SIGINT / SIGTERM stop it cleanly with its counts (`crate::live`).

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Duration;

use super::common::{perception_for, read_kb};
use super::detect::RigSurvey;
use super::{CmdResult, InputError, Outcome};
use crate::live::detector::LiveDetector;
use crate::live::foxglove_view::FoxgloveView;
use crate::live::queue::DropOldest;
use crate::live::stats::Stats;
use crate::live::{self, Arrival, JsonLines, Sink, ros2, signal};
use qftr_core::scan::LaserMount;

/// Arguments of `qftr live`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The knowledge base.
    #[arg(long, value_name = "KB.json")]
    pub kb: PathBuf,
    /// Subscribe to ROS 2 scans (and odometry) and publish detections and tracks to ROS 2.
    #[arg(long)]
    pub ros2: bool,
    /// Take the scans from a recording (CARMEN, ROS 1 bag, MCAP) at its own timing instead
    /// of ROS 2; with `--ros2` the results are still published to ROS 2.
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// With `--log`: play it R times as fast (0: as fast as possible).
    #[arg(long, value_name = "R", default_value_t = 1.0)]
    pub rate: f64,
    /// A `sensor_msgs/msg/LaserScan` topic; repeat it for the lasers 0, 1, ... of a rig.
    #[arg(long, value_name = "TOPIC", default_values_t = vec!["/scan".to_string()])]
    pub scan_topic: Vec<String>,
    /// A `nav_msgs/msg/Odometry` topic (default: none; the detector matches scans instead).
    #[arg(long, value_name = "TOPIC")]
    pub odom_topic: Option<String>,
    /// How long a scan may wait for the odometry at its stamp, milliseconds (then it takes the
    /// nearest pose); the wait counts in the latency.
    #[arg(long, value_name = "MS", default_value_t = 50.0)]
    pub odom_wait_ms: f64,
    /// Where a laser sits on the robot, `X,Y,YAW_DEG` (metres, degrees); one per
    /// `--scan-topic`, in order (default: at the robot's origin).
    #[arg(long, value_name = "X,Y,YAW_DEG")]
    pub mount: Vec<String>,
    /// The topic of the detections (`geometry_msgs/msg/PoseArray`).
    #[arg(long, value_name = "TOPIC", default_value = "/qftr/detections")]
    pub detections_topic: String,
    /// The topic of the tracks (`nav_msgs/msg/Odometry`, one message per track).
    #[arg(long, value_name = "TOPIC", default_value = "/qftr/tracks")]
    pub tracks_topic: String,
    /// The frame of the tracks' positions.
    #[arg(long, value_name = "FRAME", default_value = "odom")]
    pub tracks_frame: String,
    /// The DDS domain (default: `ROS_DOMAIN_ID`, else 0).
    #[arg(long, value_name = "N")]
    pub domain_id: Option<u16>,
    /// Perception settings from this scenario instead of the knowledge base's.
    #[arg(long, value_name = "S")]
    pub perception: Option<String>,
    /// With `--log`: ego-motion from its odometry or by scan matching (as `qftr detect`).
    #[arg(long, value_enum)]
    pub odometry: Option<super::odometry::OdometryMode>,
    /// Instants that may wait for the detector; beyond, the oldest is dropped.
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub queue: usize,
    /// A pause in the scans longer than this restarts the detector and tracker, seconds.
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub gap_s: f64,
    /// Print latency and counts every N seconds on stderr.
    #[arg(long, value_name = "N")]
    pub stats: Option<f64>,
    /// Write the run's counts and latency percentiles as JSON to this file at the end.
    #[arg(long, value_name = "FILE")]
    pub stats_json: Option<PathBuf>,
    /// Serve the live scans, lasers' poses and tracks to Foxglove over its WebSocket protocol on
    /// PORT (default 8765; 0: any free port, printed).
    #[arg(long, value_name = "PORT", num_args = 0..=1, default_missing_value = "8765")]
    pub foxglove: Option<u16>,
    /// The address the Foxglove server listens on.
    #[arg(long, value_name = "HOST", default_value = "127.0.0.1")]
    pub foxglove_host: String,
    /// Print each laser message's detections as JSON Lines on stdout (as `qftr detect --json`).
    #[arg(long)]
    pub json: bool,
    /// Stop after this many seconds (default: until the log ends, or SIGINT / SIGTERM).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
}

fn parse_mount(text: &str) -> Result<LaserMount, InputError> {
    let v: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| InputError(format!("--mount {text}: give X,Y,YAW_DEG")))?;
    match v[..] {
        [x, y, yaw] if v.iter().all(|x| x.is_finite()) => Ok(LaserMount {
            x,
            y,
            yaw: yaw.to_radians(),
            height: 0.4,
        }),
        _ => Err(InputError(format!("--mount {text}: give X,Y,YAW_DEG"))),
    }
}

/// Runs `qftr live`.
pub fn run(args: Args) -> CmdResult {
    // First of all, so that a stop asked for while the node starts is not lost (a process
    // started in the background may inherit SIGINT ignored until then).
    signal::install();
    if !args.ros2 && args.log.is_none() {
        return Err(InputError("give a source: --ros2 or --log FILE".into()).into());
    }

    if !(args.rate >= 0.0 && args.rate.is_finite()) {
        return Err(InputError(format!("--rate {}: give 0 or more", args.rate)).into());
    }
    if args.gap_s.is_nan() || args.gap_s <= 0.0 {
        return Err(InputError(format!("--gap-s {}: give more than 0", args.gap_s)).into());
    }
    let kb = read_kb(&args.kb)?;
    let target = kb.target;
    let mut params = perception_for(&kb, args.perception.as_deref())?;
    let log = match &args.log {
        Some(p) => Some(super::recording::read_log(p, &Default::default())?),
        None => None,
    };
    let rig = match (&log, &args.log) {
        (Some(log), Some(path)) => {
            let mut survey = RigSurvey::default();
            for m in &log.lasers {
                survey.see(m, path)?;
            }
            super::odometry::apply(args.odometry, log, path, &mut params);
            survey.rig()
        }
        _ => {
            let mut rig: Vec<LaserMount> = args
                .mount
                .iter()
                .map(|m| parse_mount(m))
                .collect::<Result<_, _>>()?;
            if rig.len() > args.scan_topic.len() {
                return Err(InputError("more --mount than --scan-topic".into()).into());
            }
            rig.resize(args.scan_topic.len(), LaserMount::default());
            params.scan_matching = args.odom_topic.is_none();
            rig
        }
    };
    let lasers = rig.len();
    let tp = super::track::read_tracker(None, target)?;
    let mut detector = LiveDetector::new(kb, params, rig, tp, args.gap_s)
        .map_err(|e| InputError(format!("{}: {e}", args.kb.display())))?;
    let stop = signal::flag();
    let queue: DropOldest<Arrival> = DropOldest::new(args.queue);
    let mut sinks: Vec<Box<dyn Sink>> = Vec::new();
    if args.json {
        sinks.push(Box::new(JsonLines));
    }
    if let Some(port) = args.foxglove {
        let view = FoxgloveView::start(&args.foxglove_host, port, lasers)?;
        eprintln!("foxglove: ws://{}:{}", args.foxglove_host, view.port());
        sinks.push(Box::new(view));
    }
    let (mut node, reader) = if args.ros2 {
        // The scans and odometry are subscribed to only when no log plays them.
        let subscribe = log.is_none();
        let (dt, tt) = (args.detections_topic.clone(), args.tracks_topic.clone());
        let (st, ot) = (args.scan_topic.clone(), args.odom_topic.clone());
        let mut names = vec![dt.clone(), tt.clone()];
        if subscribe {
            names.extend(st.iter().chain(&ot).cloned());
        }
        let what = format!("publishers and subscriptions on {}", names.join(", "));
        let (n, (detections, tracks, reader)) = ros2::node_with(
            "qftr_live",
            ros2::domain_id(args.domain_id)?,
            &what,
            ros2::SETUP_DEADLINE,
            ros2::SETUP_ATTEMPTS,
            move |n| {
                let detections =
                    ros2::publisher(n, &dt, "geometry_msgs", "PoseArray", ros2::default_qos())?;
                let tracks = ros2::publisher(n, &tt, "nav_msgs", "Odometry", ros2::default_qos())?;
                if !subscribe {
                    return Ok((detections, tracks, None));
                }
                let scans = st
                    .iter()
                    .map(|t| {
                        ros2::subscription(n, t, "sensor_msgs", "LaserScan", ros2::sensor_qos())
                    })
                    .collect::<anyhow::Result<Vec<_>>>()?;
                let odom = match &ot {
                    Some(t) => Some(ros2::subscription(
                        n,
                        t,
                        "nav_msgs",
                        "Odometry",
                        ros2::sensor_qos(),
                    )?),
                    None => None,
                };
                Ok((detections, tracks, Some(ros2::Reader { scans, odom })))
            },
        )?;
        sinks.push(Box::new(ros2::Ros2Sink {
            detections,
            tracks,
            tracks_frame: args.tracks_frame.clone(),
        }));
        (Some(n), reader)
    } else {
        (None, None)
    };
    if let Some(d) = args.duration {
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs_f64(d.max(0.0)));
            signal::request_stop();
        });
    }
    let counts = ros2::ReaderCounts::default();
    let mut stats = Stats::new(args.stats.map(|s| Duration::from_secs_f64(s.max(0.1))));
    let mut log_received = 0;
    std::thread::scope(|scope| -> anyhow::Result<()> {
        let source = scope.spawn(|| -> anyhow::Result<u64> {
            match (&log, reader) {
                (Some(log), _) => Ok(live::log_source::replay_into(log, args.rate, &queue, stop)),
                (None, Some(r)) => {
                    let wait = Duration::from_secs_f64(args.odom_wait_ms.max(0.0) / 1e3);
                    r.run(&queue, stop, &counts, args.gap_s, wait)?;
                    Ok(0)
                }
                (None, None) => Ok(0),
            }
        });
        let worked = live::run_worker(&queue, &mut detector, &mut sinks, stop, &mut stats);
        // The worker ends on its own only when the source is done, or on a stop request.
        signal::request_stop();
        queue.close();
        log_received = source
            .join()
            .map_err(|_| anyhow::anyhow!("the reader thread panicked"))??;
        worked
    })?;
    let received = log_received + counts.received.load(Ordering::Relaxed);
    let mut summary = stats.summary(received, counts.bad_messages.load(Ordering::Relaxed));
    let no_odometry = counts.no_odometry.load(Ordering::Relaxed);
    if no_odometry > 0 {
        summary.bad.insert("no_odometry".into(), no_odometry);
    }
    let stale = counts.stale_odometry.load(Ordering::Relaxed);
    eprintln!(
        "live: {} instants received, {} processed, {} dropped, {} bad{}, {} gaps{}; latency p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms; {:.1} s",
        summary.received,
        summary.processed,
        summary.dropped,
        summary.bad.values().sum::<u64>(),
        if summary.bad.is_empty() {
            String::new()
        } else {
            format!(
                " ({})",
                summary
                    .bad
                    .iter()
                    .map(|(k, v)| format!("{k} {v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        },
        summary.gaps,
        if stale > 0 {
            format!(", {stale} scans with stale odometry")
        } else {
            String::new()
        },
        summary.latency.p50_ms,
        summary.latency.p99_ms,
        summary.latency.max_ms,
        summary.wall_s
    );
    if let Some(p) = &args.stats_json {
        qftr_bench::atomic::write_atomic(p, serde_json::to_string_pretty(&summary)?.as_bytes())?;
    }
    // The DDS participant's teardown (its goodbye to the peers) is bounded: a peer that
    // vanished must not keep the node from exiting once its counts are out.
    if let Some(n) = node.take() {
        let (done, finished) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            drop(n);
            let _ = done.send(());
        });
        if finished.recv_timeout(DDS_TEARDOWN).is_err() {
            eprintln!(
                "live: the DDS participant did not shut down within {} s; exiting without waiting",
                DDS_TEARDOWN.as_secs()
            );
        }
    }
    Ok(Outcome::Ok)
}

/// How long `live --ros2` waits for the DDS participant to shut down after a stop.
const DDS_TEARDOWN: Duration = Duration::from_secs(3);
