//! MCAP export for Foxglove and ROS 2 users (`qftr simulate --format mcap`): a dataset opens in
//! Foxglove with no ROS install.
//!
//! Channels (JSON message encoding, JSON-schema schemas named after the Foxglove types):
//! - `/laser/<name>` (`foxglove.LaserScan`): each laser's scans, in frame `laser_<name>`;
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

use qftr_core::scan::Pose2;
use qftr_sim::{Frame, Scene, Shape2};
use serde_json::{Value, json};

use crate::error::ScenarioError;
use crate::output::RigEntry;

fn time(t: f64) -> Value {
    let ns = (t.max(0.0) * 1e9).round() as u64;
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

fn pose(x: f64, y: f64, z: f64, yaw: f64) -> Value {
    let (s, c) = (yaw / 2.0).sin_cos();
    json!({"position": {"x": x, "y": y, "z": z}, "orientation": {"x": 0.0, "y": 0.0, "z": s, "w": c}})
}

fn vec3_schema() -> Value {
    json!({"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}})
}

fn time_schema() -> Value {
    json!({"type": "object", "title": "time", "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}})
}

fn pose_schema() -> Value {
    json!({"type": "object", "title": "foxglove.Pose", "properties": {
        "position": vec3_schema(),
        "orientation": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}}
    }})
}

fn color_schema() -> Value {
    json!({"type": "object", "properties": {"r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}}})
}

/// The JSON schema of a Foxglove message type used here.
pub fn schema(name: &str) -> Value {
    match name {
        "foxglove.LaserScan" => json!({
            "title": "foxglove.LaserScan", "description": "A single scan from a planar laser range-finder", "type": "object",
            "properties": {
                "timestamp": time_schema(), "frame_id": {"type": "string"}, "pose": pose_schema(),
                "start_angle": {"type": "number"}, "end_angle": {"type": "number"},
                "ranges": {"type": "array", "items": {"type": "number"}},
                "intensities": {"type": "array", "items": {"type": "number"}}
            }
        }),
        "foxglove.PoseInFrame" => json!({
            "title": "foxglove.PoseInFrame", "description": "A timestamped pose for an object or reference frame in 3D space", "type": "object",
            "properties": {"timestamp": time_schema(), "frame_id": {"type": "string"}, "pose": pose_schema()}
        }),
        "foxglove.FrameTransforms" => json!({
            "title": "foxglove.FrameTransforms", "description": "An array of FrameTransform messages", "type": "object",
            "properties": {"transforms": {"type": "array", "items": {"type": "object", "title": "foxglove.FrameTransform", "properties": {
                "timestamp": time_schema(), "parent_frame_id": {"type": "string"}, "child_frame_id": {"type": "string"},
                "translation": vec3_schema(), "rotation": pose_schema()["properties"]["orientation"].clone()
            }}}}
        }),
        _ => {
            let primitive = |extra: Value| {
                let mut p =
                    json!({"pose": pose_schema(), "size": vec3_schema(), "color": color_schema()});
                if let (Some(m), Value::Object(e)) = (p.as_object_mut(), extra) {
                    m.extend(e);
                }
                json!({"type": "object", "properties": p})
            };
            json!({
                "title": "foxglove.SceneUpdate", "description": "An update to the entities displayed in a 3D scene", "type": "object",
                "properties": {
                    "deletions": {"type": "array", "items": {"type": "object", "title": "foxglove.SceneEntityDeletion", "properties": {
                        "timestamp": time_schema(), "type": {"type": "integer", "description": "0 MATCHING_ID, 1 ALL"}, "id": {"type": "string"}
                    }}},
                    "entities": {"type": "array", "items": {"type": "object", "title": "foxglove.SceneEntity", "properties": {
                        "timestamp": time_schema(), "frame_id": {"type": "string"}, "id": {"type": "string"},
                        "lifetime": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
                        "frame_locked": {"type": "boolean"},
                        "metadata": {"type": "array", "items": {"type": "object", "properties": {"key": {"type": "string"}, "value": {"type": "string"}}}},
                        "arrows": {"type": "array"}, "spheres": {"type": "array"}, "lines": {"type": "array"},
                        "triangles": {"type": "array"}, "texts": {"type": "array"}, "models": {"type": "array"},
                        "cubes": {"type": "array", "items": primitive(json!({}))},
                        "cylinders": {"type": "array", "items": primitive(json!({"bottom_scale": {"type": "number"}, "top_scale": {"type": "number"}}))}
                    }}}
                }
            })
        }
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
    writer: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    ids: BTreeMap<String, u16>,
    seq: u32,
}

fn merr(path: &Path) -> impl Fn(mcap::McapError) -> ScenarioError + '_ {
    move |e| ScenarioError::Mcap {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn cylinder(x: f64, y: f64, z: f64, diameter: f64, height: f64, rgba: [f64; 4]) -> Value {
    json!({"pose": pose(x, y, z, 0.0), "size": {"x": diameter, "y": diameter, "z": height},
           "bottom_scale": 1.0, "top_scale": 1.0, "color": {"r": rgba[0], "g": rgba[1], "b": rgba[2], "a": rgba[3]}})
}

fn cube(x: f64, y: f64, z: f64, size: [f64; 3], yaw: f64, rgba: [f64; 4]) -> Value {
    json!({"pose": pose(x, y, z, yaw), "size": {"x": size[0], "y": size[1], "z": size[2]},
           "color": {"r": rgba[0], "g": rgba[1], "b": rgba[2], "a": rgba[3]}})
}

fn entity(t: f64, id: String, cylinders: Vec<Value>, cubes: Vec<Value>) -> Value {
    json!({"timestamp": time(t), "frame_id": "world", "id": id, "lifetime": {"sec": 0, "nsec": 0},
           "frame_locked": false, "metadata": [], "arrows": [], "cubes": cubes, "spheres": [],
           "cylinders": cylinders, "lines": [], "triangles": [], "texts": [], "models": []})
}

impl McapExporter {
    /// Creates the file, its schemas and channels, and writes the static scene at time 0.
    pub fn create(path: &Path, rig: &[RigEntry], scene: &Scene) -> Result<Self, ScenarioError> {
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
        for (topic, sname) in channels(rig) {
            let sid = match schema_ids.get(sname) {
                Some(&id) => id,
                None => {
                    let data = serde_json::to_vec(&schema(sname)).unwrap_or_default();
                    let id = writer.add_schema(sname, "jsonschema", &data).map_err(&e)?;
                    schema_ids.insert(sname, id);
                    id
                }
            };
            let id = writer
                .add_channel(sid, &topic, "json", &BTreeMap::new())
                .map_err(&e)?;
            ids.insert(topic, id);
        }
        let mut me = Self {
            writer,
            path: path.to_path_buf(),
            ids,
            seq: 0,
        };
        me.scene(scene)?;
        Ok(me)
    }

    fn put(&mut self, topic: &str, t: f64, msg: &Value) -> Result<(), ScenarioError> {
        let Some(&channel_id) = self.ids.get(topic) else {
            return Ok(());
        };
        let data = serde_json::to_vec(msg).unwrap_or_default();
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
        let msg =
            json!({"deletions": [], "entities": [entity(0.0, "hall".into(), cylinders, cubes)]});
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
            let msg = json!({
                "timestamp": time(t), "frame_id": format!("laser_{}", r.name), "pose": pose(0.0, 0.0, 0.0, 0.0),
                "start_angle": scan.angle_min, "end_angle": end, "ranges": scan.ranges, "intensities": []
            });
            self.put(&format!("/laser/{}", r.name), t, &msg)?;
        }
        let tf = |parent: &str, child: String, p: Pose2, z: f64| {
            let q = pose(p.x, p.y, z, p.theta);
            json!({"timestamp": time(t), "parent_frame_id": parent, "child_frame_id": child,
                   "translation": q["position"].clone(), "rotation": q["orientation"].clone()})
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
        self.put("/tf", t, &json!({"transforms": transforms}))?;
        for (topic, p) in [
            ("/robot/true_pose", frame.true_pose),
            ("/robot/odom_pose", frame.odom),
        ] {
            self.put(topic, t, &json!({"timestamp": time(t), "frame_id": "world", "pose": pose(p.x, p.y, 0.0, p.theta)}))?;
        }
        let height_of = |laser: u16| {
            rig.get(usize::from(laser))
                .map(|r| r.mount.height)
                .unwrap_or(0.4)
        };
        let entities: Vec<Value> = frame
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
        let msg = json!({"deletions": [{"timestamp": time(t), "type": 1, "id": ""}], "entities": entities});
        self.put("/people", t, &msg)
    }

    /// Writes the summary and closes the file.
    pub fn finish(mut self) -> Result<(), ScenarioError> {
        self.writer.finish().map_err(merr(&self.path))?;
        Ok(())
    }
}

/// Channels and message counts of an MCAP file: `(topic, schema name, messages)`, in channel
/// id order. Reads every message (checks the file end to end).
pub fn summarize(path: &Path) -> Result<Vec<(String, String, usize)>, ScenarioError> {
    let bytes = std::fs::read(path).map_err(|source| ScenarioError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let bad = |m: String| ScenarioError::BadDataset {
        file: path.display().to_string(),
        line: None,
        reason: m,
    };
    let mut counts: BTreeMap<u16, (String, String, usize)> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).map_err(|e| bad(e.to_string()))? {
        let m = m.map_err(|e| bad(e.to_string()))?;
        serde_json::from_slice::<Value>(&m.data)
            .map_err(|e| bad(format!("message on {}: {e}", m.channel.topic)))?;
        let schema = m
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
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
