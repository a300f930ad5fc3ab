//! MCAP export for Foxglove and ROS 2 users (`qftr simulate --format mcap`): a dataset opens in
//! Foxglove with no ROS install.
//!
//! Messages are the official Foxglove schemas (the Foxglove SDK's `foxglove::schemas` types),
//! protobuf-encoded, each channel's schema the SDK's own `FileDescriptorSet`, so Foxglove and
//! any MCAP reader with protobuf support decode them with the schemas Foxglove publishes.
//! Channels:
//! - `/laser/<name>` (`foxglove.LaserScan`): each laser's scans, in frame `laser_<name>`. A
//!   beam with no return (the scan's maximum range) is written as NaN: `foxglove.LaserScan` has
//!   no range limits, so Foxglove draws every finite range (and +inf) as a point and skips only
//!   NaN ([`NO_RETURN`]); the channel's metadata holds the laser's `range_max`;
//! - `/tf` (`foxglove.FrameTransforms`): `world -> base_link` (true pose) and
//!   `base_link -> laser_<name>` (mountings), every frame, so scans show in the world;
//! - `/robot/true_pose`, `/robot/odom_pose` (`foxglove.PoseInFrame`, frame `world`: odometry
//!   starts at the true start pose and drifts from it);
//! - `/people` (`foxglove.SceneUpdate`): a translucent cylinder per person (green walking,
//!   orange standing) and a thin disc per leg cross-section at its laser's height;
//! - `/scene` (`foxglove.SceneUpdate`, once at time 0): walls and clutter.
//!
//! Message log times are the simulated time in nanoseconds.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use foxglove::schemas::{
    Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms, LaserScan, Pose,
    PoseInFrame, Quaternion, SceneEntity, SceneEntityDeletion, SceneUpdate, Timestamp, Vector3,
};
use foxglove::{Decode, Encode};
use qftr_core::scan::Pose2;
use qftr_sim::{Frame, Scene, Shape2};

use crate::error::ScenarioError;
use crate::formats::rig::RigEntry;

/// The range written for a beam with no return: NaN, the one value Foxglove's 3D panel never
/// draws for a `foxglove.LaserScan` (it keeps ranges in [-inf, +inf]).
pub const NO_RETURN: f64 = f64::NAN;

pub(crate) fn time(t: f64) -> Timestamp {
    let ns = nanos(t);
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

pub(crate) fn pose(x: f64, y: f64, z: f64, yaw: f64) -> Pose {
    let (s, c) = (yaw / 2.0).sin_cos();
    Pose {
        position: Some(Vector3 { x, y, z }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }),
    }
}

pub(crate) fn color(rgba: [f64; 4]) -> Option<Color> {
    Some(Color {
        r: rgba[0],
        g: rgba[1],
        b: rgba[2],
        a: rgba[3],
    })
}

/// The official schema of a Foxglove message type used here: `(name, encoding, data)`, the
/// data a protobuf `FileDescriptorSet` from the Foxglove SDK.
pub fn schema(name: &str) -> Option<foxglove::Schema> {
    match name {
        "foxglove.LaserScan" => LaserScan::get_schema(),
        "foxglove.PoseInFrame" => PoseInFrame::get_schema(),
        "foxglove.FrameTransforms" => FrameTransforms::get_schema(),
        "foxglove.SceneUpdate" => SceneUpdate::get_schema(),
        _ => None,
    }
}

/// The topics and schemas an export of `rig` has, in channel order.
pub fn channels(rig: &[RigEntry]) -> Vec<(String, &'static str)> {
    let mut v: Vec<(String, &'static str)> = rig
        .iter()
        .map(|r| (format!("/laser/{}", r.name), "foxglove.LaserScan"))
        .collect();
    v.push(("/tf".into(), "foxglove.FrameTransforms"));
    v.push(("/robot/true_pose".into(), "foxglove.PoseInFrame"));
    v.push(("/robot/odom_pose".into(), "foxglove.PoseInFrame"));
    v.push(("/people".into(), "foxglove.SceneUpdate"));
    v.push(("/scene".into(), "foxglove.SceneUpdate"));
    v
}

/// Writes a run as MCAP.
pub struct McapExporter {
    out: McapOut,
}

/// An MCAP file of Foxglove channels: creates the schemas and channels, then encodes and
/// writes messages by topic (shared by the dataset export and `qftr track --mcap`).
pub(crate) struct McapOut {
    writer: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    ids: BTreeMap<String, u16>,
    seq: u32,
}

impl McapOut {
    /// Creates `path` with one channel per `(topic, schema name, metadata)`, in that order.
    pub(crate) fn create(
        path: &Path,
        channels: Vec<(String, &'static str, BTreeMap<String, String>)>,
    ) -> Result<Self, ScenarioError> {
        let f = File::create(path).map_err(|source| ScenarioError::Write {
            path: path.to_path_buf(),
            source,
        })?;
        let e = merr(path);
        let mut writer = mcap::WriteOptions::new()
            .profile("")
            .library("qftr")
            .create(BufWriter::new(f))
            .map_err(&e)?;
        let mut schema_ids: BTreeMap<&str, u16> = BTreeMap::new();
        let mut ids = BTreeMap::new();
        for (topic, sname, metadata) in channels {
            let sid = match schema_ids.get(sname) {
                Some(&id) => id,
                None => {
                    let sc = schema(sname).ok_or_else(|| ScenarioError::Mcap {
                        path: path.to_path_buf(),
                        message: format!("no schema for {sname}"),
                    })?;
                    let id = writer
                        .add_schema(&sc.name, &sc.encoding, &sc.data)
                        .map_err(&e)?;
                    schema_ids.insert(sname, id);
                    id
                }
            };
            let id = writer
                .add_channel(sid, &topic, "protobuf", &metadata)
                .map_err(&e)?;
            ids.insert(topic, id);
        }
        Ok(Self {
            writer,
            path: path.to_path_buf(),
            ids,
            seq: 0,
        })
    }

    /// Encodes `msg` and writes it on `topic` at time `t` (seconds); an unknown topic is
    /// skipped.
    pub(crate) fn put(
        &mut self,
        topic: &str,
        t: f64,
        msg: &impl Encode,
    ) -> Result<(), ScenarioError> {
        let Some(&channel_id) = self.ids.get(topic) else {
            return Ok(());
        };
        let mut data = Vec::with_capacity(msg.encoded_len().unwrap_or(256));
        msg.encode(&mut data).map_err(|err| ScenarioError::Mcap {
            path: self.path.clone(),
            message: format!("encoding a message on {topic}: {err}"),
        })?;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.seq,
            log_time: nanos(t),
            publish_time: nanos(t),
        };
        self.seq = self.seq.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, &data)
            .map_err(merr(&self.path))
    }

    /// Writes the summary and closes the file.
    pub(crate) fn finish(mut self) -> Result<(), ScenarioError> {
        self.writer.finish().map_err(merr(&self.path))?;
        Ok(())
    }
}

fn merr(path: &Path) -> impl Fn(mcap::McapError) -> ScenarioError + '_ {
    move |e| ScenarioError::Mcap {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

pub(crate) fn cylinder(
    x: f64,
    y: f64,
    z: f64,
    diameter: f64,
    height: f64,
    rgba: [f64; 4],
) -> CylinderPrimitive {
    CylinderPrimitive {
        pose: Some(pose(x, y, z, 0.0)),
        size: Some(Vector3 {
            x: diameter,
            y: diameter,
            z: height,
        }),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: color(rgba),
    }
}

fn cube(x: f64, y: f64, z: f64, size: [f64; 3], yaw: f64, rgba: [f64; 4]) -> CubePrimitive {
    CubePrimitive {
        pose: Some(pose(x, y, z, yaw)),
        size: Some(Vector3 {
            x: size[0],
            y: size[1],
            z: size[2],
        }),
        color: color(rgba),
    }
}

fn entity(
    t: f64,
    id: String,
    cylinders: Vec<CylinderPrimitive>,
    cubes: Vec<CubePrimitive>,
) -> SceneEntity {
    SceneEntity {
        timestamp: Some(time(t)),
        frame_id: "world".into(),
        id,
        cubes,
        cylinders,
        ..SceneEntity::default()
    }
}

impl McapExporter {
    /// Creates the file, its schemas and channels, and writes the static scene at time 0.
    pub fn create(path: &Path, rig: &[RigEntry], scene: &Scene) -> Result<Self, ScenarioError> {
        let list = channels(rig)
            .into_iter()
            .map(|(topic, sname)| {
                // A laser's channel records its maximum range, which `foxglove.LaserScan` lacks.
                let metadata: BTreeMap<String, String> = rig
                    .iter()
                    .filter(|r| topic == format!("/laser/{}", r.name))
                    .map(|r| ("range_max".to_string(), r.range_max.to_string()))
                    .collect();
                (topic, sname, metadata)
            })
            .collect();
        let mut me = Self {
            out: McapOut::create(path, list)?,
        };
        me.scene(scene)?;
        Ok(me)
    }

    fn put(&mut self, topic: &str, t: f64, msg: &impl Encode) -> Result<(), ScenarioError> {
        self.out.put(topic, t, msg)
    }

    fn scene(&mut self, scene: &Scene) -> Result<(), ScenarioError> {
        let grey = [0.6, 0.6, 0.65, 1.0];
        let mut cubes = Vec::new();
        for w in &scene.walls {
            let [a, b] = *w;
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            cubes.push(cube(
                (a[0] + b[0]) / 2.0,
                (a[1] + b[1]) / 2.0,
                0.5,
                [dx.hypot(dy), 0.05, 1.0],
                dy.atan2(dx),
                grey,
            ));
        }
        let mut cylinders = Vec::new();
        for o in &scene.objects {
            for p in &o.parts {
                let (z, h) = ((p.z_min + p.z_max) / 2.0, p.z_max - p.z_min);
                match p.shape {
                    Shape2::Circle { center, radius } => cylinders.push(cylinder(
                        center[0],
                        center[1],
                        z,
                        2.0 * radius,
                        h,
                        [0.45, 0.35, 0.25, 1.0],
                    )),
                    Shape2::Box { center, half, yaw } => cubes.push(cube(
                        center[0],
                        center[1],
                        z,
                        [2.0 * half[0], 2.0 * half[1], h],
                        yaw,
                        [0.45, 0.35, 0.25, 1.0],
                    )),
                    Shape2::Segment { a, b } => {
                        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                        cubes.push(cube(
                            (a[0] + b[0]) / 2.0,
                            (a[1] + b[1]) / 2.0,
                            z,
                            [dx.hypot(dy), 0.03, h],
                            dy.atan2(dx),
                            grey,
                        ));
                    }
                }
            }
        }
        let msg = SceneUpdate {
            deletions: Vec::new(),
            entities: vec![entity(0.0, "hall".into(), cylinders, cubes)],
        };
        self.put("/scene", 0.0, &msg)
    }

    /// Writes one frame's messages.
    pub fn frame(&mut self, frame: &Frame, rig: &[RigEntry]) -> Result<(), ScenarioError> {
        let t = frame.time;
        for scan in &frame.scans {
            let Some(r) = rig.get(scan.laser) else {
                continue;
            };
            let end =
                scan.angle_min + scan.angle_increment * scan.ranges.len().saturating_sub(1) as f64;
            let msg = LaserScan {
                timestamp: Some(time(t)),
                frame_id: format!("laser_{}", r.name),
                pose: Some(pose(0.0, 0.0, 0.0, 0.0)),
                start_angle: scan.angle_min,
                end_angle: end,
                ranges: scan
                    .ranges
                    .iter()
                    .map(|&x| {
                        if x.is_finite() && x > 0.0 && x < scan.range_max {
                            f64::from(x)
                        } else {
                            NO_RETURN
                        }
                    })
                    .collect(),
                intensities: Vec::new(),
            };
            self.put(&format!("/laser/{}", r.name), t, &msg)?;
        }
        let tf = |parent: &str, child: String, p: Pose2, z: f64| {
            let q = pose(p.x, p.y, z, p.theta);
            FrameTransform {
                timestamp: Some(time(t)),
                parent_frame_id: parent.into(),
                child_frame_id: child,
                translation: q.position,
                rotation: q.orientation,
            }
        };
        let mut transforms = vec![tf("world", "base_link".into(), frame.true_pose, 0.0)];
        for r in rig {
            transforms.push(tf(
                "base_link",
                format!("laser_{}", r.name),
                r.mount.pose(),
                r.mount.height,
            ));
        }
        self.put("/tf", t, &FrameTransforms { transforms })?;
        for (topic, p) in [
            ("/robot/true_pose", frame.true_pose),
            ("/robot/odom_pose", frame.odom),
        ] {
            let msg = PoseInFrame {
                timestamp: Some(time(t)),
                frame_id: "world".into(),
                pose: Some(pose(p.x, p.y, 0.0, p.theta)),
            };
            self.put(topic, t, &msg)?;
        }
        let height_of = |laser: u16| {
            rig.get(usize::from(laser))
                .map(|r| r.mount.height)
                .unwrap_or(0.4)
        };
        let entities: Vec<SceneEntity> = frame
            .people
            .iter()
            .map(|p| {
                let body = if p.standing {
                    [1.0, 0.6, 0.1, 0.35]
                } else {
                    [0.2, 0.8, 0.3, 0.35]
                };
                let mut cyl = vec![cylinder(p.position[0], p.position[1], 0.85, 0.4, 1.7, body)];
                for l in &p.legs {
                    cyl.push(cylinder(
                        l.position[0],
                        l.position[1],
                        height_of(l.laser),
                        2.0 * l.radius,
                        0.04,
                        [0.1, 0.3, 0.9, 0.9],
                    ));
                }
                entity(t, format!("person-{}", p.id), cyl, vec![])
            })
            .collect();
        let msg = SceneUpdate {
            deletions: vec![SceneEntityDeletion {
                timestamp: Some(time(t)),
                r#type: foxglove::schemas::scene_entity_deletion::Type::All as i32,
                id: String::new(),
            }],
            entities,
        };
        self.put("/people", t, &msg)
    }

    /// Writes the summary and closes the file.
    pub fn finish(self) -> Result<(), ScenarioError> {
        self.out.finish()
    }
}

/// Decodes one message of a Foxglove schema used here (checks it is well formed).
fn decode(schema: &str, data: &[u8]) -> Result<(), String> {
    let r = match schema {
        "foxglove.LaserScan" => LaserScan::decode(data).map(drop),
        "foxglove.PoseInFrame" => PoseInFrame::decode(data).map(drop),
        "foxglove.FrameTransforms" => FrameTransforms::decode(data).map(drop),
        "foxglove.SceneUpdate" => SceneUpdate::decode(data).map(drop),
        other => return Err(format!("unknown schema `{other}`")),
    };
    r.map_err(|e| e.to_string())
}

fn read_file(path: &Path) -> Result<Vec<u8>, ScenarioError> {
    std::fs::read(path).map_err(|source| ScenarioError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// The error for a malformed MCAP file at `path`.
fn bad_mcap(path: &Path) -> impl Fn(String) -> ScenarioError + '_ {
    move |reason| ScenarioError::BadDataset {
        file: path.display().to_string(),
        line: None,
        reason,
    }
}

/// Reads the `foxglove.LaserScan` messages of an MCAP file: `(topic, log time ns, scan)`, in
/// file order (what a Foxglove user sees; no-return beams are NaN).
pub fn read_laser_scans(path: &Path) -> Result<Vec<(String, u64, LaserScan)>, ScenarioError> {
    let bytes = read_file(path)?;
    let bad = bad_mcap(path);
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).map_err(|e| bad(e.to_string()))? {
        let m = m.map_err(|e| bad(e.to_string()))?;
        if m.channel
            .schema
            .as_ref()
            .is_some_and(|s| s.name == "foxglove.LaserScan")
        {
            let scan = LaserScan::decode(&m.data[..])
                .map_err(|e| bad(format!("message on {}: {e}", m.channel.topic)))?;
            out.push((m.channel.topic.clone(), m.log_time, scan));
        }
    }
    Ok(out)
}

/// Channels and message counts of an MCAP file: `(topic, schema name, messages)`, in channel
/// id order. Reads every message (checks the file end to end).
pub fn summarize(path: &Path) -> Result<Vec<(String, String, usize)>, ScenarioError> {
    let bytes = read_file(path)?;
    let bad = bad_mcap(path);
    let mut counts: BTreeMap<u16, (String, String, usize)> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).map_err(|e| bad(e.to_string()))? {
        let m = m.map_err(|e| bad(e.to_string()))?;
        let schema = m
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        decode(&schema, &m.data)
            .map_err(|e| bad(format!("message on {}: {e}", m.channel.topic)))?;
        counts
            .entry(m.channel.id)
            .or_insert_with(|| (m.channel.topic.clone(), schema, 0))
            .2 += 1;
    }
    if let Ok(Some(summary)) = mcap::Summary::read(&bytes) {
        for (id, c) in &summary.channels {
            counts.entry(*id).or_insert_with(|| {
                (
                    c.topic.clone(),
                    c.schema
                        .as_ref()
                        .map(|s| s.name.clone())
                        .unwrap_or_default(),
                    0,
                )
            });
        }
    }
    Ok(counts.into_values().collect())
}
