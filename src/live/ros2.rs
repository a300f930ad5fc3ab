//! The ROS 2 side (ros2-client on RustDDS; nothing of ROS to install): a node that subscribes
//! to `sensor_msgs/msg/LaserScan` (sensor-data QoS: best effort, keep last 5) and
//! `nav_msgs/msg/Odometry`, and publishes the detections (`geometry_msgs/msg/PoseArray`, one
//! pose per person in the laser's frame, with the scan's stamp) and the tracks
//! (`nav_msgs/msg/Odometry`, one message per confirmed track: `child_frame_id` `person_<id>`,
//! the position in the odometry frame, heading along the velocity, the speed as
//! `twist.twist.linear.x`). A message that does not decode is counted and skipped.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use qftr_core::scan::{LaserScan as Scan, Pose2};
use ros2_client::ros2::{QosPolicies, QosPolicyBuilder, policy};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
    Subscription,
};

use super::detector::LiveOutput;
use super::messages::{
    Header, LaserScan, Odometry, Point, Pose, PoseArray, PoseWithCovariance, Quaternion, Time,
    Twist, TwistWithCovariance, Vector3,
};
use super::queue::DropOldest;
use super::{Arrival, Sink};

/// The DDS domain: `domain`, else `ROS_DOMAIN_ID`, else 0.
pub fn domain_id(domain: Option<u16>) -> anyhow::Result<u16> {
    if let Some(d) = domain {
        return Ok(d);
    }
    match std::env::var("ROS_DOMAIN_ID") {
        Ok(v) if !v.trim().is_empty() => v
            .trim()
            .parse()
            .map_err(|_| anyhow::anyhow!("ROS_DOMAIN_ID `{v}` is not a domain id (0-232)")),
        _ => Ok(0),
    }
}

/// A ROS 2 node named `name` on `domain`, its spinner (the ROS graph: discovery info, the
/// matched counts) running on a thread of its own until the node is dropped.
pub fn node(name: &str, domain: u16) -> anyhow::Result<Node> {
    let ctx =
        Context::with_options(ContextOptions::new().domain_id(domain)).context("starting DDS")?;
    let mut node = ctx
        .new_node(NodeName::new("/", name)?, NodeOptions::new())
        .context("creating the ROS 2 node")?;
    let spinner = node.spinner().context("the node's spinner")?;
    std::thread::Builder::new()
        .name("ros2-spinner".into())
        .spawn(move || {
            let _ = futures::executor::block_on(spinner.spin());
        })
        .context("starting the spinner")?;
    Ok(node)
}

/// How long making a node and its endpoints may take before that participant is given up
/// (see [`node_with`]).
pub const SETUP_DEADLINE: Duration = Duration::from_secs(10);

/// Participants [`node_with`] makes before it gives up.
pub const SETUP_ATTEMPTS: usize = 3;

/// A node named `name` on `domain` and what `setup` makes on it (its publishers and
/// subscriptions), made on a thread of their own. RustDDS 0.11 can block for good while it
/// creates an endpoint (a bounded channel to its event loop, sent to while it holds the
/// participant's discovery database), seen once in some ten test runs on a loaded machine:
/// a participant not done after `deadline` is left behind with its thread and a new one is
/// made, `attempts` times in all; then the error says what did not finish. `what` names the
/// endpoints for that message.
pub fn node_with<T: Send + 'static>(
    name: &str,
    domain: u16,
    what: &str,
    deadline: Duration,
    attempts: usize,
    setup: impl Fn(&mut Node) -> anyhow::Result<T> + Send + Sync + 'static,
) -> anyhow::Result<(Node, T)> {
    let setup = std::sync::Arc::new(setup);
    for attempt in 1..=attempts.max(1) {
        let (tx, rx) = std::sync::mpsc::channel();
        let (name_t, setup) = (name.to_string(), std::sync::Arc::clone(&setup));
        std::thread::Builder::new()
            .name("ros2-setup".into())
            .spawn(move || {
                let made = node(&name_t, domain).and_then(|mut n| {
                    let t = setup(&mut n)?;
                    Ok((n, t))
                });
                let _ = tx.send(made);
            })
            .context("starting the DDS setup")?;
        match rx.recv_timeout(deadline) {
            Ok(made) => return made,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => eprintln!(
                "ros2: {name}: DDS did not finish making {what} in {:.0} s (attempt {attempt} \
                 of {attempts}){}",
                deadline.as_secs_f64(),
                if attempt < attempts {
                    "; starting a new participant"
                } else {
                    ""
                }
            ),
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                anyhow::bail!("ros2: {name}: the DDS setup thread ended without an answer")
            }
        }
    }
    anyhow::bail!(
        "ros2: {name} on DDS domain {domain}: making {what} did not finish in {:.0} s, {attempts} \
         times (RustDDS blocked); try again",
        deadline.as_secs_f64()
    )
}

/// Waits until a publisher of `publishers` has a matched subscription, at most `timeout`;
/// returns whether one has.
pub fn wait_for_subscribers<M: serde::Serialize>(
    node: &Node,
    publishers: &[&Publisher<M>],
    timeout: Duration,
    stop: &AtomicBool,
) -> bool {
    let start = Instant::now();
    while start.elapsed() < timeout && !stop.load(Ordering::Relaxed) {
        if publishers
            .iter()
            .any(|p| p.get_subscription_count(node) > 0)
        {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    false
}

/// ROS 2's sensor-data QoS: best effort, keep last 5, volatile.
pub fn sensor_qos() -> QosPolicies {
    QosPolicyBuilder::new()
        .history(policy::History::KeepLast { depth: 5 })
        .reliability(policy::Reliability::BestEffort)
        .durability(policy::Durability::Volatile)
        .build()
}

/// ROS 2's default QoS: reliable, keep last 10, volatile.
pub fn default_qos() -> QosPolicies {
    QosPolicyBuilder::new()
        .history(policy::History::KeepLast { depth: 10 })
        .reliability(policy::Reliability::Reliable {
            max_blocking_time: ros2_client::ros2::Duration::from_millis(100),
        })
        .durability(policy::Durability::Volatile)
        .build()
}

/// A ROS name (`/scan`, `scan`, `/robot/scan`) as ros2-client's namespace and base name.
fn name(topic: &str) -> anyhow::Result<Name> {
    let t = topic.trim();
    let t = t.strip_prefix('/').unwrap_or(t);
    let (ns, base) = match t.rsplit_once('/') {
        Some((ns, base)) => (format!("/{ns}"), base),
        None => ("/".to_string(), t),
    };
    Name::new(&ns, base).map_err(|e| anyhow::anyhow!("topic `{topic}`: {e:?}"))
}

/// The topic `topic` of type `package/msg/type` with `qos`.
fn topic_of(
    node: &Node,
    topic: &str,
    package: &str,
    type_name: &str,
    qos: &QosPolicies,
) -> anyhow::Result<ros2_client::rustdds::Topic> {
    node.create_topic(&name(topic)?, MessageTypeName::new(package, type_name), qos)
        .with_context(|| format!("topic {topic}"))
}

/// A publisher of `M` (type `package/msg/type`) on `topic` with `qos`.
pub fn publisher<M: serde::Serialize>(
    node: &mut Node,
    topic: &str,
    package: &str,
    type_name: &str,
    qos: QosPolicies,
) -> anyhow::Result<Publisher<M>> {
    let t = topic_of(node, topic, package, type_name, &qos)?;
    node.create_publisher::<M>(&t, Some(qos))
        .with_context(|| format!("publisher on {topic}"))
}

/// A subscription to `M` on `topic` with `qos`.
pub fn subscription<M: 'static>(
    node: &mut Node,
    topic: &str,
    package: &str,
    type_name: &str,
    qos: QosPolicies,
) -> anyhow::Result<Subscription<M>> {
    let t = topic_of(node, topic, package, type_name, &qos)?;
    node.create_subscription::<M>(&t, Some(qos))
        .with_context(|| format!("subscription to {topic}"))
}

/// A `LaserScan` message as laser `laser`'s scan: its readings as recorded (REP 117 gives
/// their meaning with the message's own `range_min` and `range_max`).
pub fn scan_of(m: &LaserScan, laser: usize) -> Scan {
    Scan {
        laser,
        timestamp: m.header.stamp.secs(),
        angle_min: f64::from(m.angle_min),
        angle_increment: f64::from(m.angle_increment),
        range_min: m.range_min,
        range_max: m.range_max,
        ranges: m.ranges.clone(),
    }
}

/// `scan` as a `LaserScan` message in `frame`.
pub fn message_of(scan: &Scan, frame: &str) -> LaserScan {
    let n = scan.ranges.len().max(1) - 1;
    LaserScan {
        header: Header {
            stamp: Time::from_secs(scan.timestamp),
            frame_id: frame.to_string(),
        },
        angle_min: scan.angle_min as f32,
        angle_max: (scan.angle_min + n as f64 * scan.angle_increment) as f32,
        angle_increment: scan.angle_increment as f32,
        time_increment: 0.0,
        scan_time: 0.0,
        range_min: scan.range_min,
        range_max: scan.range_max,
        ranges: scan.ranges.clone(),
        intensities: Vec::new(),
    }
}

/// `pose` as an `Odometry` message at `t` (`odom` -> `base_link`).
pub fn odometry_of(pose: Pose2, t: f64) -> Odometry {
    Odometry {
        header: Header {
            stamp: Time::from_secs(t),
            frame_id: "odom".into(),
        },
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point {
                    x: pose.x,
                    y: pose.y,
                    z: 0.0,
                },
                orientation: Quaternion::yaw(pose.theta),
            },
            ..Default::default()
        },
        twist: TwistWithCovariance::default(),
    }
}

/// The last odometry poses received, to give each scan the pose at its stamp.
#[derive(Default)]
pub struct OdomBuffer {
    poses: VecDeque<(f64, Pose2)>,
}

impl OdomBuffer {
    /// Adds a pose (poses out of order are dropped).
    pub fn add(&mut self, t: f64, p: Pose2) {
        if !t.is_finite() || self.poses.back().is_some_and(|&(last, _)| t < last) {
            return;
        }
        self.poses.push_back((t, p));
        while self.poses.len() > 256 {
            self.poses.pop_front();
        }
    }

    /// The stamp of the newest pose.
    pub fn newest(&self) -> Option<f64> {
        self.poses.back().map(|&(t, _)| t)
    }

    /// The pose at `t`: interpolated between the poses around it, else the nearest one; and
    /// the age of the nearest pose, seconds. `None` before any pose.
    pub fn at(&self, t: f64) -> Option<(Pose2, f64)> {
        let i = self.poses.partition_point(|&(s, _)| s <= t);
        let nearest = |&(s, p): &(f64, Pose2)| (p, (t - s).abs());
        match (i.checked_sub(1).map(|j| self.poses[j]), self.poses.get(i)) {
            (Some(a), Some(b)) if b.0 > a.0 => {
                let f = (t - a.0) / (b.0 - a.0);
                let d = qftr_core::scan::normalize_angle(b.1.theta - a.1.theta);
                let p = Pose2::new(
                    a.1.x + f * (b.1.x - a.1.x),
                    a.1.y + f * (b.1.y - a.1.y),
                    a.1.theta + f * d,
                );
                Some((p, (t - a.0).min(b.0 - t)))
            }
            (Some(a), _) => Some(nearest(&a)),
            (None, Some(b)) => Some(nearest(b)),
            (None, None) => None,
        }
    }
}

/// What the reader counted.
#[derive(Default)]
pub struct ReaderCounts {
    /// Instants pushed.
    pub received: AtomicU64,
    /// Messages that did not decode.
    pub bad_messages: AtomicU64,
    /// Scans whose nearest odometry was older than the gap: pushed at that pose.
    pub stale_odometry: AtomicU64,
    /// Scans that came before any odometry: skipped (the detector cannot place them).
    pub no_odometry: AtomicU64,
}

/// The node's inputs: one subscription per laser, and the odometry's.
pub struct Reader {
    /// Laser `k`'s scans.
    pub scans: Vec<Subscription<LaserScan>>,
    /// The odometry, if any.
    pub odom: Option<Subscription<Odometry>>,
}

impl Reader {
    /// Reads until `stop`: every scan becomes an [`Arrival`] with the odometry at its stamp
    /// (waiting at most `odom_wait` for it), pushed into `queue` (never blocking on it).
    /// Odometry older than `gap_s` is counted.
    pub fn run(
        self,
        queue: &DropOldest<Arrival>,
        stop: &AtomicBool,
        counts: &ReaderCounts,
        gap_s: f64,
        odom_wait: Duration,
    ) -> anyhow::Result<()> {
        use mio::{Events, Poll, PollOpt, Ready, Token};
        let poll = Poll::new()?;
        for (k, s) in self.scans.iter().enumerate() {
            poll.register(s, Token(k + 1), Ready::readable(), PollOpt::edge())?;
        }
        if let Some(o) = &self.odom {
            poll.register(o, Token(0), Ready::readable(), PollOpt::edge())?;
        }
        let mut events = Events::with_capacity(64);
        let mut odom = OdomBuffer::default();
        let mut pending: VecDeque<(Instant, Scan, String)> = VecDeque::new();
        while !stop.load(Ordering::Relaxed) {
            let timeout = if pending.is_empty() { 50 } else { 2 };
            poll.poll(&mut events, Some(Duration::from_millis(timeout)))?;
            // Odometry first, so a scan finds the pose sent just before it.
            if let Some(o) = &self.odom {
                loop {
                    match o.take() {
                        Ok(Some((m, _))) => {
                            let p = &m.pose.pose;
                            odom.add(
                                m.header.stamp.secs(),
                                Pose2::new(p.position.x, p.position.y, p.orientation.yaw_angle()),
                            );
                        }
                        Ok(None) => break,
                        // Counted, and the draining goes on at the next round (at most 50 ms
                        // on): a reader that kept failing must not keep the loop from
                        // seeing a stop.
                        Err(_) => {
                            counts.bad_messages.fetch_add(1, Ordering::Relaxed);
                            break;
                        }
                    }
                }
            }
            for (k, s) in self.scans.iter().enumerate() {
                loop {
                    match s.take() {
                        Ok(Some((m, _))) => {
                            let frame = m.header.frame_id.clone();
                            pending.push_back((Instant::now(), scan_of(&m, k), frame));
                        }
                        Ok(None) => break,
                        // Counted, and the draining goes on at the next round (at most 50 ms
                        // on): a reader that kept failing must not keep the loop from
                        // seeing a stop.
                        Err(_) => {
                            counts.bad_messages.fetch_add(1, Ordering::Relaxed);
                            break;
                        }
                    }
                }
            }
            // A scan waits for the odometry at its stamp (sent on another topic, it may come a
            // moment later), at most `odom_wait`; then it takes the nearest pose.
            while let Some((arrived, scan, _)) = pending.front() {
                let ready = self.odom.is_none()
                    || odom.newest().is_some_and(|t| t >= scan.timestamp)
                    || arrived.elapsed() >= odom_wait;
                if !ready {
                    break;
                }
                let Some((arrived, scan, frame)) = pending.pop_front() else {
                    break;
                };
                counts.received.fetch_add(1, Ordering::Relaxed);
                let pose = match (&self.odom, odom.at(scan.timestamp)) {
                    (None, _) => Pose2::default(),
                    (Some(_), Some((p, age))) => {
                        if age > gap_s {
                            counts.stale_odometry.fetch_add(1, Ordering::Relaxed);
                        }
                        p
                    }
                    (Some(_), None) => {
                        counts.no_odometry.fetch_add(1, Ordering::Relaxed);
                        continue;
                    }
                };
                queue.push(Arrival {
                    scans: vec![scan],
                    odom: pose,
                    arrived,
                    frame_ids: vec![frame],
                });
            }
        }
        queue.close();
        Ok(())
    }
}

/// Publishes the detections and tracks.
pub struct Ros2Sink {
    /// `geometry_msgs/msg/PoseArray`.
    pub detections: Publisher<PoseArray>,
    /// `nav_msgs/msg/Odometry`, one per track.
    pub tracks: Publisher<Odometry>,
    /// The frame of the tracks (the odometry frame).
    pub tracks_frame: String,
}

impl Sink for Ros2Sink {
    fn publish(&mut self, a: &Arrival, out: &LiveOutput) -> anyhow::Result<()> {
        for m in &out.detections {
            let poses = m
                .detections
                .iter()
                .map(|d| Pose {
                    position: Point {
                        x: d.laser_xy[0],
                        y: d.laser_xy[1],
                        z: 0.0,
                    },
                    orientation: Quaternion::default(),
                })
                .collect();
            self.detections
                .publish(PoseArray {
                    header: Header {
                        stamp: Time::from_secs(m.timestamp),
                        frame_id: a.frame_of(m.laser).to_string(),
                    },
                    poses,
                })
                .map_err(|e| anyhow::anyhow!("publishing detections: {e:?}"))?;
        }
        // Every message of an instant carries the same tracks: publish them once.
        if let Some(m) = out.tracks.first() {
            for t in &m.tracks {
                let [vx, vy] = t.velocity_xy;
                let speed = vx.hypot(vy);
                let msg = Odometry {
                    header: Header {
                        stamp: Time::from_secs(m.timestamp),
                        frame_id: self.tracks_frame.clone(),
                    },
                    child_frame_id: format!("person_{}", t.id),
                    pose: PoseWithCovariance {
                        pose: Pose {
                            position: Point {
                                x: t.odom_xy[0],
                                y: t.odom_xy[1],
                                z: 0.0,
                            },
                            orientation: Quaternion::yaw(if speed > 0.0 {
                                vy.atan2(vx)
                            } else {
                                0.0
                            }),
                        },
                        ..Default::default()
                    },
                    twist: TwistWithCovariance {
                        twist: Twist {
                            linear: Vector3 {
                                x: speed,
                                y: 0.0,
                                z: 0.0,
                            },
                            angular: Vector3::default(),
                        },
                        ..Default::default()
                    },
                };
                self.tracks
                    .publish(msg)
                    .map_err(|e| anyhow::anyhow!("publishing tracks: {e:?}"))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odometry_is_interpolated_at_the_scans_stamp() {
        let mut b = OdomBuffer::default();
        assert!(b.at(1.0).is_none());
        b.add(1.0, Pose2::new(0.0, 0.0, 3.0));
        b.add(2.0, Pose2::new(2.0, 4.0, -3.0));
        b.add(1.5, Pose2::new(9.0, 9.0, 0.0)); // out of order: dropped
        let (p, age) = b.at(1.25).unwrap();
        assert!((p.x - 0.5).abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12);
        // Across +-pi the short way round.
        let turn = qftr_core::scan::normalize_angle(-3.0 - 3.0);
        assert!((qftr_core::scan::normalize_angle(p.theta - (3.0 + 0.25 * turn))).abs() < 1e-12);
        assert!((age - 0.25).abs() < 1e-12);
        let (p, age) = b.at(5.0).unwrap();
        assert_eq!((p.x, age), (2.0, 3.0));
    }

    /// A domain of its own per test process, away from the integration tests' (11-210).
    fn test_domain(k: u32) -> u16 {
        (std::process::id() % 10 + 220 + k) as u16
    }

    #[test]
    fn a_setup_that_blocks_is_left_behind_and_made_again() {
        use std::sync::atomic::AtomicUsize;
        let calls = std::sync::Arc::new(AtomicUsize::new(0));
        let c = std::sync::Arc::clone(&calls);
        // The first participant's setup never finishes (as RustDDS blocking in an endpoint's
        // creation); the second one's does.
        let (_node, made) = node_with(
            "qftr_setup_test",
            test_domain(0),
            "a test publisher",
            Duration::from_secs(5),
            3,
            move |n| {
                if c.fetch_add(1, Ordering::SeqCst) == 0 {
                    std::thread::sleep(Duration::from_secs(3600));
                }
                publisher::<Odometry>(n, "/setup_test", "nav_msgs", "Odometry", sensor_qos())
                    .map(|_| "made")
            },
        )
        .expect("the second participant");
        assert_eq!((made, calls.load(Ordering::SeqCst)), ("made", 2));
        // Every attempt blocked: an error naming what did not finish, after the attempts.
        let start = Instant::now();
        let Err(e) = node_with(
            "qftr_setup_test",
            test_domain(1),
            "a publisher on /never",
            Duration::from_millis(300),
            2,
            |_| -> anyhow::Result<()> {
                std::thread::sleep(Duration::from_secs(3600));
                Ok(())
            },
        ) else {
            panic!("no participant finishes, yet one did");
        };
        assert!(e.to_string().contains("a publisher on /never"), "{e}");
        assert!(e.to_string().contains("2 times"), "{e}");
        assert!(start.elapsed() < Duration::from_secs(60));
    }

    #[test]
    fn topic_names_split_into_namespace_and_base() {
        assert!(name("/scan").is_ok());
        assert!(name("robot/front/scan").is_ok());
        assert!(name("/bad//name").is_err());
    }
}
