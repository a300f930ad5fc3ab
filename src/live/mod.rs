//! Detection and tracking as scans arrive (`qftr live`, `qftr replay`): readers push each
//! instant into a [`queue::DropOldest`] queue, one worker runs the [`detector::LiveDetector`]
//! on the newest waiting instant and hands the result to every [`Sink`] (JSON Lines on stdout,
//! the ROS 2 topics), timing each from its arrival to its publication.

pub mod detector;
pub mod foxglove_view;
pub mod log_source;
pub mod messages;
pub mod queue;
pub mod ros2;
pub mod signal;
pub mod stats;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use qftr_core::scan::{LaserScan, Pose2};

use detector::{LiveDetector, LiveOutput};
use queue::{DropOldest, Pop};
use stats::Stats;

/// One instant as it arrived: its scans, the robot's odometry pose then, and when it came.
pub struct Arrival {
    /// The scans (one per laser that sampled).
    pub scans: Vec<LaserScan>,
    /// The odometry pose (the origin when the detector matches scans instead).
    pub odom: Pose2,
    /// When the reader received it.
    pub arrived: Instant,
    /// Each scan's frame (`header.frame_id` of its message, or `laser` / `laser_<k>` for a
    /// recording).
    pub frame_ids: Vec<String>,
}

impl Arrival {
    /// The frame of laser `laser`'s scan in this instant.
    pub fn frame_of(&self, laser: usize) -> &str {
        self.scans
            .iter()
            .position(|s| s.laser == laser)
            .and_then(|i| self.frame_ids.get(i))
            .map_or("laser", String::as_str)
    }
}

/// The frame qftr gives laser `k` of a recording: `laser`, then `laser_1`, `laser_2`, ...
pub fn recording_frame(k: usize) -> String {
    if k == 0 {
        "laser".into()
    } else {
        format!("laser_{k}")
    }
}

/// Where the worker puts each processed instant.
pub trait Sink: Send {
    /// Publishes `out`, the result of `a`.
    fn publish(&mut self, a: &Arrival, out: &LiveOutput) -> anyhow::Result<()>;
}

/// JSON Lines on stdout: one `qftr detect --json` object per laser message.
pub struct JsonLines;

impl Sink for JsonLines {
    fn publish(&mut self, _a: &Arrival, out: &LiveOutput) -> anyhow::Result<()> {
        use std::io::Write;
        let mut o = std::io::stdout().lock();
        for m in &out.detections {
            writeln!(o, "{}", serde_json::to_string(m)?)?;
        }
        o.flush()?;
        Ok(())
    }
}

/// Runs the worker until the queue is closed and empty or `stop` is set: pops the oldest
/// waiting instant, detects, publishes to every sink, and records the latency from arrival to
/// the last sink. A sink's error is counted in `stats` and the worker goes on.
pub fn run_worker(
    queue: &DropOldest<Arrival>,
    detector: &mut LiveDetector,
    sinks: &mut [Box<dyn Sink>],
    stop: &AtomicBool,
    stats: &mut Stats,
) -> anyhow::Result<()> {
    loop {
        match queue.pop(Duration::from_millis(50)) {
            Pop::Item(a) => {
                let scans = a.scans.clone();
                if let Some(out) = detector.instant(scans, a.odom)? {
                    for s in sinks.iter_mut() {
                        if let Err(e) = s.publish(&a, &out) {
                            stats.sink_error(&e);
                        }
                    }
                    stats.latency(a.arrived.elapsed());
                }
            }
            Pop::Timeout => {}
            Pop::Closed => break,
        }
        stats.tick(queue.dropped(), &detector.counts);
        if stop.load(Ordering::Relaxed) {
            break;
        }
    }
    stats.tick(queue.dropped(), &detector.counts);
    Ok(())
}
