//! MCAP files as inputs (ROS 2 recordings and Foxglove files), into a
//! [`Recording`]. Channels are recognised by their schema name and
//! message encoding:
//!
//! | schema | encoding | gives |
//! | --- | --- | --- |
//! | `sensor_msgs/msg/LaserScan` | `cdr` (ROS 2) | scans |
//! | `nav_msgs/msg/Odometry` | `cdr` | odometry |
//! | `tf2_msgs/msg/TFMessage` | `cdr` | the frame tree (`/tf`, `/tf_static`) |
//! | `sensor_msgs/LaserScan`, `nav_msgs/Odometry`, `tf2_msgs/TFMessage` | `ros1` | the same, ROS 1 serialised |
//! | `foxglove.LaserScan` | `protobuf` (our own export, `qftr simulate --format mcap`), `json` | scans |
//! | `foxglove.FrameTransforms`, `foxglove.FrameTransform` | `protobuf`, `json` | the frame tree |
//! | `foxglove.PoseInFrame` on a topic whose name says `odom` | `protobuf`, `json` | odometry |
//!
//! ROS 2 messages are CDR (OMG XCDR1, as ROS 2's rmw layers write it): a 4-byte encapsulation
//! header says the byte order, then every primitive is aligned to its size from the end of the
//! header, strings and sequences are `uint32`-prefixed (strings count their closing NUL). The
//! decoder here is bounds-checked field by field, so that a corrupted length is an error naming
//! the field, not an allocation of gigabytes.
//!
//! A `foxglove.LaserScan` has no `range_min` / `range_max`: a NaN or infinite range (a JSON
//! `null`) is no return; `range_max` is the channel's `range_max` metadata where it has one (our
//! exporter writes it), else the topic's largest finite range; `range_min` is the CARMEN
//! reader's default. Its `pose` (the scan's origin in `frame_id`) joins the frame tree.

use std::collections::BTreeMap;
use std::path::Path;

use foxglove::Decode;
use qftr_core::scan::Pose2;
use serde::Deserialize;

use crate::recordings::bag;
use crate::recordings::carmen::DEFAULT_RANGE_MIN;
use crate::recordings::error::LogError;
use crate::recordings::recording::{
    RecordedPose, RecordedScan, RecordedTransform, Recording, frame_name, yaw_of,
};
use crate::recordings::ros_messages::{self, Wire};

/// The first bytes of an MCAP file.
pub const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// A CDR (XCDR1) reader over one message.
pub(crate) struct Cdr<'a> {
    buf: &'a [u8],
    pos: usize,
    little: bool,
}

impl<'a> Cdr<'a> {
    /// Reads the encapsulation header.
    pub(crate) fn new(data: &'a [u8]) -> Result<Self, String> {
        if data.len() < 4 {
            return Err(format!(
                "{} bytes: too short for a CDR encapsulation header",
                data.len()
            ));
        }
        let little = match data[1] {
            0 | 2 => false,
            1 | 3 => true,
            k => return Err(format!("unknown CDR encapsulation kind {k}")),
        };
        Ok(Self {
            buf: &data[4..],
            pos: 0,
            little,
        })
    }

    fn take(&mut self, n: usize, align: usize, field: &str) -> Result<&'a [u8], String> {
        let start = self.pos.next_multiple_of(align);
        let left = self.buf.len().saturating_sub(start);
        if left < n {
            return Err(format!(
                "field `{field}`: needs {n} bytes, the message has {left} left (truncated?)"
            ));
        }
        self.pos = start + n;
        Ok(&self.buf[start..start + n])
    }
}

impl Wire for Cdr<'_> {
    // At least the stamp (8 bytes) and 7 float64 (56), whatever the frame ids.
    const MIN_TRANSFORM_BYTES: usize = 64;

    fn u32(&mut self, field: &str) -> Result<u32, String> {
        let b: [u8; 4] = self.take(4, 4, field)?.try_into().unwrap_or([0; 4]);
        Ok(if self.little {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    fn f32(&mut self, field: &str) -> Result<f32, String> {
        Ok(f32::from_bits(self.u32(field)?))
    }

    fn f64(&mut self, field: &str) -> Result<f64, String> {
        let b: [u8; 8] = self.take(8, 8, field)?.try_into().unwrap_or([0; 8]);
        Ok(f64::from_bits(if self.little {
            u64::from_le_bytes(b)
        } else {
            u64::from_be_bytes(b)
        }))
    }

    fn skip_f64s(&mut self, n: usize, field: &str) -> Result<(), String> {
        for _ in 0..n {
            self.f64(field)?;
        }
        Ok(())
    }

    fn string(&mut self, field: &str) -> Result<String, String> {
        let n = self.u32(field)? as usize;
        let b = self.take(n, 1, field)?;
        let b = b.strip_suffix(&[0]).unwrap_or(b);
        Ok(String::from_utf8_lossy(b).into_owned())
    }

    fn f32s(&mut self, field: &str) -> Result<Vec<f32>, String> {
        let n = self.u32(field)? as usize;
        let little = self.little;
        let b = self.take(n.saturating_mul(4), 4, field)?;
        Ok(b.chunks_exact(4)
            .map(|c| {
                let a = [c[0], c[1], c[2], c[3]];
                f32::from_bits(if little {
                    u32::from_le_bytes(a)
                } else {
                    u32::from_be_bytes(a)
                })
            })
            .collect())
    }

    /// `std_msgs/msg/Header`: `(stamp, frame_id)` (`builtin_interfaces/Time`: int32 sec,
    /// uint32 nanosec).
    fn header(&mut self) -> Result<(f64, String), String> {
        let sec = self.u32("header.stamp.sec")? as i32;
        let ns = self.u32("header.stamp.nanosec")?;
        let frame = self.string("header.frame_id")?;
        Ok((f64::from(sec) + f64::from(ns) * 1e-9, frame))
    }
}

/// Decodes a ROS 2 `sensor_msgs/msg/LaserScan` (CDR).
pub(crate) fn laser_scan_cdr(
    data: &[u8],
    log_time: f64,
    record: usize,
) -> Result<RecordedScan, String> {
    ros_messages::laser_scan(Cdr::new(data)?, log_time, record)
}

/// Decodes a ROS 2 `nav_msgs/msg/Odometry` (CDR).
pub(crate) fn odometry_cdr(data: &[u8], record: usize) -> Result<RecordedPose, String> {
    ros_messages::odometry(Cdr::new(data)?, record)
}

/// Decodes a ROS 2 `tf2_msgs/msg/TFMessage` (CDR).
pub(crate) fn tf_cdr(data: &[u8], is_static: bool) -> Result<Vec<RecordedTransform>, String> {
    ros_messages::tf_message(Cdr::new(data)?, data.len(), is_static)
}

#[derive(Deserialize, Default)]
struct FoxTime {
    #[serde(default)]
    sec: u64,
    #[serde(default)]
    nsec: u64,
}

impl FoxTime {
    fn seconds(&self) -> f64 {
        self.sec as f64 + self.nsec as f64 * 1e-9
    }
}

#[derive(Deserialize, Default)]
struct FoxVec {
    #[serde(default)]
    x: f64,
    #[serde(default)]
    y: f64,
}

#[derive(Deserialize)]
struct FoxQuat {
    #[serde(default)]
    x: f64,
    #[serde(default)]
    y: f64,
    #[serde(default)]
    z: f64,
    #[serde(default = "one")]
    w: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for FoxQuat {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

#[derive(Deserialize, Default)]
struct FoxPose {
    #[serde(default)]
    position: FoxVec,
    #[serde(default)]
    orientation: FoxQuat,
}

impl FoxPose {
    fn pose2(&self) -> Pose2 {
        let q = &self.orientation;
        Pose2::new(self.position.x, self.position.y, yaw_of(q.x, q.y, q.z, q.w))
    }
}

#[derive(Deserialize)]
struct FoxLaserScan {
    #[serde(default)]
    timestamp: FoxTime,
    #[serde(default)]
    frame_id: String,
    #[serde(default)]
    pose: FoxPose,
    start_angle: f64,
    end_angle: f64,
    ranges: Vec<Option<f32>>,
}

#[derive(Deserialize)]
struct FoxTransform {
    #[serde(default)]
    timestamp: FoxTime,
    parent_frame_id: String,
    child_frame_id: String,
    #[serde(default)]
    translation: FoxVec,
    #[serde(default)]
    rotation: FoxQuat,
}

impl FoxTransform {
    fn recorded(&self, is_static: bool) -> RecordedTransform {
        let q = &self.rotation;
        RecordedTransform {
            stamp: self.timestamp.seconds(),
            parent: self.parent_frame_id.clone(),
            child: self.child_frame_id.clone(),
            pose: Pose2::new(
                self.translation.x,
                self.translation.y,
                yaw_of(q.x, q.y, q.z, q.w),
            ),
            is_static,
        }
    }
}

#[derive(Deserialize)]
struct FoxTransforms {
    #[serde(default)]
    transforms: Vec<FoxTransform>,
}

#[derive(Deserialize)]
struct FoxPoseInFrame {
    #[serde(default)]
    timestamp: FoxTime,
    #[serde(default)]
    pose: FoxPose,
}

/// What a channel carries, by schema name and encoding.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Scan,
    Odometry,
    Tf,
    Other,
}

fn kind_of(schema: &str, topic: &str) -> Kind {
    match schema {
        "sensor_msgs/msg/LaserScan" | "sensor_msgs/LaserScan" | "foxglove.LaserScan" => Kind::Scan,
        "nav_msgs/msg/Odometry" | "nav_msgs/Odometry" => Kind::Odometry,
        "foxglove.PoseInFrame" if topic.to_ascii_lowercase().contains("odom") => Kind::Odometry,
        "tf2_msgs/msg/TFMessage"
        | "tf2_msgs/TFMessage"
        | "foxglove.FrameTransforms"
        | "foxglove.FrameTransform" => Kind::Tf,
        _ => Kind::Other,
    }
}

fn json<'a, T: Deserialize<'a>>(data: &'a [u8]) -> Result<T, String> {
    serde_json::from_slice(data).map_err(|e| format!("JSON: {e}"))
}

/// A `foxglove.LaserScan`, however encoded.
struct FoxScan<'a> {
    stamp: f64,
    frame_id: &'a str,
    origin: Pose2,
    start_angle: f64,
    end_angle: f64,
    /// No return as +inf.
    ranges: Vec<f32>,
}

/// The maximum range a channel's metadata records (`range_max`, as our exporter writes it), or
/// NaN: set once the topic is read (its largest finite range).
fn range_max_of(channel: &mcap::Channel) -> f32 {
    channel
        .metadata
        .get("range_max")
        .and_then(|v| v.parse::<f32>().ok())
        .filter(|v| v.is_finite() && *v > 0.0)
        .unwrap_or(f32::NAN)
}

/// Adds a `foxglove.LaserScan` to `out`; a scan origin other than its frame's becomes a frame
/// of its own under it.
fn fox_scan(
    out: &mut Recording,
    topic: &str,
    m: FoxScan<'_>,
    range_max: f32,
    log_time: f64,
    number: usize,
) -> Result<(), String> {
    let n = m.ranges.len();
    if n < 2 {
        return Err(format!("field `ranges`: {n} ranges, at least 2 needed"));
    }
    let mut frame_id = m.frame_id.to_string();
    if m.origin != Pose2::default() {
        let own = format!("{}#scan", frame_name(m.frame_id));
        out.transforms.push(RecordedTransform {
            stamp: m.stamp,
            parent: m.frame_id.to_string(),
            child: own.clone(),
            pose: m.origin,
            is_static: false,
        });
        frame_id = own;
    }
    out.scans
        .entry(topic.into())
        .or_default()
        .push(RecordedScan {
            stamp: m.stamp,
            frame_id,
            angle_min: m.start_angle,
            angle_increment: (m.end_angle - m.start_angle) / (n - 1) as f64,
            range_min: DEFAULT_RANGE_MIN,
            range_max,
            ranges: m.ranges,
            log_time,
            record: number,
        });
    Ok(())
}

fn fox_pose(p: &foxglove::schemas::Pose) -> Pose2 {
    let t = p.position.as_ref();
    let q = p.orientation.as_ref();
    Pose2::new(
        t.map_or(0.0, |t| t.x),
        t.map_or(0.0, |t| t.y),
        q.map_or(0.0, |q| yaw_of(q.x, q.y, q.z, q.w)),
    )
}

fn fox_transform(t: &foxglove::schemas::FrameTransform, is_static: bool) -> RecordedTransform {
    let tr = t.translation.as_ref();
    let q = t.rotation.as_ref();
    RecordedTransform {
        stamp: t.timestamp.map_or(0.0, |t| t.total_nanos() as f64 * 1e-9),
        parent: t.parent_frame_id.clone(),
        child: t.child_frame_id.clone(),
        pose: Pose2::new(
            tr.map_or(0.0, |t| t.x),
            tr.map_or(0.0, |t| t.y),
            q.map_or(0.0, |q| yaw_of(q.x, q.y, q.z, q.w)),
        ),
        is_static,
    }
}

/// Decodes one message of a recognised channel into `out`.
fn decode(out: &mut Recording, kind: Kind, m: &mcap::Message, number: usize) -> Result<(), String> {
    let (topic, encoding, data) = (
        &m.channel.topic,
        &m.channel.message_encoding[..],
        &m.data[..],
    );
    let schema = m.channel.schema.as_ref().map_or("", |s| s.name.as_str());
    let m_channel = &m.channel;
    let log_time = m.log_time as f64 * 1e-9;
    let is_static = topic == "/tf_static";
    match (kind, encoding) {
        (Kind::Scan, "cdr") => {
            let s = laser_scan_cdr(data, log_time, number)?;
            out.scans.entry(topic.into()).or_default().push(s);
        }
        (Kind::Scan, "ros1") => {
            let s = bag::laser_scan(data, log_time, number)?;
            out.scans.entry(topic.into()).or_default().push(s);
        }
        (Kind::Scan, "json") => {
            let m: FoxLaserScan = json(data)?;
            let ranges = m
                .ranges
                .iter()
                .map(|r| r.unwrap_or(f32::INFINITY))
                .collect();
            let scan = FoxScan {
                stamp: m.timestamp.seconds(),
                frame_id: &m.frame_id,
                origin: m.pose.pose2(),
                start_angle: m.start_angle,
                end_angle: m.end_angle,
                ranges,
            };
            fox_scan(out, topic, scan, range_max_of(m_channel), log_time, number)?;
        }
        (Kind::Scan, "protobuf") if schema == "foxglove.LaserScan" => {
            let m =
                foxglove::schemas::LaserScan::decode(data).map_err(|e| format!("protobuf: {e}"))?;
            let origin = m.pose.as_ref().map_or(Pose2::default(), fox_pose);
            let scan = FoxScan {
                stamp: m.timestamp.map_or(0.0, |t| t.total_nanos() as f64 * 1e-9),
                frame_id: &m.frame_id,
                origin,
                start_angle: m.start_angle,
                end_angle: m.end_angle,
                // NaN (what our exporter writes for no return) and infinities: no return.
                ranges: m
                    .ranges
                    .iter()
                    .map(|&r| {
                        if r.is_finite() {
                            r as f32
                        } else {
                            f32::INFINITY
                        }
                    })
                    .collect(),
            };
            fox_scan(out, topic, scan, range_max_of(m_channel), log_time, number)?;
        }
        (Kind::Odometry, "cdr") => {
            let o = odometry_cdr(data, number)?;
            out.odometry.entry(topic.into()).or_default().push(o);
        }
        (Kind::Odometry, "ros1") => {
            let o = bag::odometry(data, number)?;
            out.odometry.entry(topic.into()).or_default().push(o);
        }
        (Kind::Odometry, "protobuf") if schema == "foxglove.PoseInFrame" => {
            let m = foxglove::schemas::PoseInFrame::decode(data)
                .map_err(|e| format!("protobuf: {e}"))?;
            out.odometry
                .entry(topic.into())
                .or_default()
                .push(RecordedPose {
                    stamp: m.timestamp.map_or(0.0, |t| t.total_nanos() as f64 * 1e-9),
                    pose: m.pose.as_ref().map_or(Pose2::default(), fox_pose),
                    tv: 0.0,
                    rv: 0.0,
                    child_frame: None,
                    record: number,
                });
        }
        (Kind::Odometry, "json") => {
            let m: FoxPoseInFrame = json(data)?;
            out.odometry
                .entry(topic.into())
                .or_default()
                .push(RecordedPose {
                    stamp: m.timestamp.seconds(),
                    pose: m.pose.pose2(),
                    tv: 0.0,
                    rv: 0.0,
                    child_frame: None,
                    record: number,
                });
        }
        (Kind::Tf, "cdr") => out.transforms.extend(tf_cdr(data, is_static)?),
        (Kind::Tf, "ros1") => out.transforms.extend(bag::tf_message(data, is_static)?),
        (Kind::Tf, "protobuf") if schema == "foxglove.FrameTransforms" => {
            let m = foxglove::schemas::FrameTransforms::decode(data)
                .map_err(|e| format!("protobuf: {e}"))?;
            out.transforms
                .extend(m.transforms.iter().map(|t| fox_transform(t, is_static)));
        }
        (Kind::Tf, "protobuf") if schema == "foxglove.FrameTransform" => {
            let t = foxglove::schemas::FrameTransform::decode(data)
                .map_err(|e| format!("protobuf: {e}"))?;
            out.transforms.push(fox_transform(&t, is_static));
        }
        (Kind::Tf, "json") => {
            if schema == "foxglove.FrameTransform" {
                let t: FoxTransform = json(data)?;
                out.transforms.push(t.recorded(is_static));
            } else {
                let m: FoxTransforms = json(data)?;
                out.transforms
                    .extend(m.transforms.iter().map(|t| t.recorded(is_static)));
            }
        }
        (Kind::Other, _) => {}
        (_, enc) => {
            return Err(format!(
                "{schema} in message encoding `{enc}` is not supported (cdr, ros1, json, and protobuf for the Foxglove schemas are)"
            ));
        }
    }
    Ok(())
}

/// Reads an MCAP file (see the module's opening comment).
pub fn read_mcap(path: &Path) -> Result<Recording, LogError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| LogError::Io {
        file: file.clone(),
        source,
    })?;
    read_mcap_bytes(&bytes, &file)
}

/// Largest uncompressed chunk a file may declare (bytes): writers use a few MB.
pub const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// A chunk record whose declared uncompressed size cannot be right: `(byte offset, why)`.
/// The mcap crate allocates the declared size before decompressing, and panics (capacity
/// overflow) or exhausts memory on a corrupt one, so the top-level records are walked first.
/// An uncompressed chunk must declare its records' length; a compressed one at most
/// [`MAX_CHUNK_BYTES`] and 1024 times its compressed length (plus 1 MiB).
fn bad_chunk(bytes: &[u8]) -> Option<(usize, String)> {
    let u64_at = |o: usize| -> Option<u64> {
        Some(u64::from_le_bytes(bytes.get(o..o + 8)?.try_into().ok()?))
    };
    let u32_at = |o: usize| -> Option<u32> {
        Some(u32::from_le_bytes(bytes.get(o..o + 4)?.try_into().ok()?))
    };
    let mut off = MCAP_MAGIC.len();
    // `off` may come from a corrupt length: checked, so it cannot overflow.
    while off.checked_add(9).is_some_and(|end| end <= bytes.len()) {
        let op = bytes[off];
        let len = u64_at(off + 1)?;
        let body = off + 9;
        if op == 0x06 {
            // Chunk: start time, end time, uncompressed size, crc, compression, records.
            let size = u64_at(body + 16)?;
            let clen = u32_at(body + 28)? as usize;
            let compression = bytes.get(body + 32..body.checked_add(32 + clen)?)?;
            let records = u64_at(body + 32 + clen)?;
            let bound = records.saturating_mul(1024).saturating_add(1 << 20);
            let bad = if compression.is_empty() {
                size != records
            } else {
                size > MAX_CHUNK_BYTES || size > bound
            };
            if bad {
                return Some((
                    off,
                    format!(
                        "declares {size} uncompressed bytes for {records} bytes of records \
                         (corrupted?)"
                    ),
                ));
            }
        }
        off = body.checked_add(usize::try_from(len).ok()?)?;
    }
    None
}

/// Longest record the reader accepts for a file of `file_len` bytes: 1024 times its length plus
/// 1 MiB, at most [`MAX_CHUNK_BYTES`] (no record can be longer than the chunk bound of
/// `bad_chunk` allows for the whole file). `MessageStream` has no such limit and allocates a
/// corrupted record length inside a chunk before reading it (a capacity-overflow panic).
fn record_length_limit(file_len: usize) -> usize {
    let bound = (file_len as u64)
        .saturating_mul(1024)
        .saturating_add(1 << 20)
        .min(MAX_CHUNK_BYTES);
    usize::try_from(bound).unwrap_or(usize::MAX)
}

/// Reads MCAP bytes (`file` names them in errors).
pub fn read_mcap_bytes(bytes: &[u8], file: &str) -> Result<Recording, LogError> {
    let rec_err = |record: String, reason: String| LogError::Record {
        file: file.into(),
        record,
        reason,
    };
    let mut out = Recording {
        file: file.into(),
        ..Recording::default()
    };
    if let Some((at, reason)) = bad_chunk(bytes) {
        return Err(rec_err(format!("chunk record at byte {at}"), reason));
    }
    // One pass, each chunk decompressed once: the mcap crate's sans-io message reader with a
    // record length limit.
    use mcap::sans_io::{LinearReaderOptions, MessageReadEvent, MessageReader};
    let mut reader = MessageReader::new_with_options(
        LinearReaderOptions::default().with_record_length_limit(record_length_limit(bytes.len())),
    );
    let mut buf = bytes;
    let mut number = 0usize;
    let mut kinds: BTreeMap<u16, Kind> = BTreeMap::new();
    while let Some(event) = reader.next_event() {
        let m = match event.map_err(|e| {
            rec_err(
                format!("the record after message {number}"),
                format!("{e} (truncated or corrupted?)"),
            )
        })? {
            MessageReadEvent::ReadRequest(need) => {
                let n = need.min(buf.len());
                reader.insert(n).copy_from_slice(&buf[..n]);
                reader.notify_read(n);
                buf = &buf[n..];
                continue;
            }
            MessageReadEvent::Message(m) => m,
        };
        number += 1;
        let ch = &m.channel;
        let schema = ch.schema.as_ref().map_or("", |s| s.name.as_str());
        let kind = *kinds
            .entry(ch.id)
            .or_insert_with(|| kind_of(schema, &ch.topic));
        let entry = out
            .topics
            .entry(ch.topic.clone())
            .or_insert_with(|| (schema.to_string(), 0));
        entry.1 += 1;
        decode(&mut out, kind, &m, number).map_err(|reason| {
            rec_err(
                format!("message {number} on {} ({schema})", ch.topic),
                reason,
            )
        })?;
    }
    // foxglove.LaserScan carries no maximum range: the topic's largest finite range.
    for scans in out.scans.values_mut() {
        if scans.iter().any(|s| s.range_max.is_nan()) {
            let max = scans
                .iter()
                .flat_map(|s| s.ranges.iter())
                .filter(|r| r.is_finite())
                .fold(0.0f32, |a, &r| a.max(r));
            let max = if max > DEFAULT_RANGE_MIN {
                max
            } else {
                f32::MAX
            };
            for s in scans.iter_mut().filter(|s| s.range_max.is_nan()) {
                s.range_max = max;
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recordings::assemble::{LogOptions, assemble};
    use qftr_core::scan::Reading;
    use serde::Serialize;

    // ROS 2 messages as serde types, written by the `cdr` crate (an encoder independent of
    // the decoder above).
    #[derive(Serialize)]
    struct Time {
        sec: i32,
        nanosec: u32,
    }
    #[derive(Serialize)]
    struct Header {
        stamp: Time,
        frame_id: String,
    }
    #[derive(Serialize)]
    struct LaserScan2 {
        header: Header,
        angle_min: f32,
        angle_max: f32,
        angle_increment: f32,
        time_increment: f32,
        scan_time: f32,
        range_min: f32,
        range_max: f32,
        ranges: Vec<f32>,
        intensities: Vec<f32>,
    }
    #[derive(Serialize)]
    struct V3 {
        x: f64,
        y: f64,
        z: f64,
    }
    #[derive(Serialize)]
    struct Q {
        x: f64,
        y: f64,
        z: f64,
        w: f64,
    }
    #[derive(Serialize)]
    struct PoseCov {
        position: V3,
        orientation: Q,
        // 36 doubles: serde arrays stop at 32, CDR lays a tuple out the same way.
        covariance: ([f64; 18], [f64; 18]),
    }
    #[derive(Serialize)]
    struct TwistCov {
        linear: V3,
        angular: V3,
        covariance: ([f64; 18], [f64; 18]),
    }
    #[derive(Serialize)]
    struct Odometry2 {
        header: Header,
        child_frame_id: String,
        pose: PoseCov,
        twist: TwistCov,
    }
    #[derive(Serialize)]
    struct Transform2 {
        header: Header,
        child_frame_id: String,
        translation: V3,
        rotation: Q,
    }
    #[derive(Serialize)]
    struct Tf2 {
        transforms: Vec<Transform2>,
    }

    fn header(t: f64, frame: &str) -> Header {
        Header {
            stamp: Time {
                sec: t.floor() as i32,
                nanosec: ((t - t.floor()) * 1e9).round() as u32,
            },
            frame_id: frame.into(),
        }
    }

    fn quat(yaw: f64) -> Q {
        let (s, c) = (yaw / 2.0).sin_cos();
        Q {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }

    /// A ROS 2 MCAP: scans, odometry and a static mount, in CDR.
    fn ros2_mcap(scans: usize) -> Vec<u8> {
        let mut w = mcap::Writer::new(std::io::Cursor::new(Vec::new())).unwrap();
        let ids: Vec<u16> = [
            ("/scan", "sensor_msgs/msg/LaserScan"),
            ("/odom", "nav_msgs/msg/Odometry"),
            ("/tf_static", "tf2_msgs/msg/TFMessage"),
        ]
        .iter()
        .map(|(topic, schema)| {
            let s = w.add_schema(schema, "ros2msg", b"").unwrap();
            w.add_channel(s, topic, "cdr", &BTreeMap::new()).unwrap()
        })
        .collect();
        let mut seq = 0;
        let mut put = |w: &mut mcap::Writer<_>, ch: u16, t: f64, data: Vec<u8>| {
            seq += 1;
            let h = mcap::records::MessageHeader {
                channel_id: ch,
                sequence: seq,
                log_time: (t * 1e9) as u64,
                publish_time: (t * 1e9) as u64,
            };
            w.write_to_known_channel(&h, &data).unwrap();
        };
        let cdr = |v: &dyn erased::Ser| v.bytes();
        let tf = Tf2 {
            transforms: vec![Transform2 {
                header: header(0.0, "base_link"),
                child_frame_id: "laser".into(),
                translation: V3 {
                    x: 0.3,
                    y: -0.1,
                    z: 0.4,
                },
                rotation: quat(0.5),
            }],
        };
        put(&mut w, ids[2], 0.0, cdr(&tf));
        for k in 0..=scans {
            let t = 10.0 + k as f64 * 0.1;
            let o = Odometry2 {
                header: header(t, "odom"),
                child_frame_id: "base_link".into(),
                pose: PoseCov {
                    position: V3 {
                        x: k as f64,
                        y: 0.0,
                        z: 0.0,
                    },
                    orientation: quat(0.0),
                    covariance: ([0.0; 18], [0.0; 18]),
                },
                twist: TwistCov {
                    linear: V3 {
                        x: 10.0,
                        y: 0.0,
                        z: 0.0,
                    },
                    angular: V3 {
                        x: 0.0,
                        y: 0.0,
                        z: 0.25,
                    },
                    covariance: ([0.0; 18], [0.0; 18]),
                },
            };
            put(&mut w, ids[1], t, cdr(&o));
            if k < scans {
                let s = LaserScan2 {
                    header: header(t + 0.05, "laser"),
                    angle_min: -1.0,
                    angle_max: 1.0,
                    angle_increment: 0.5,
                    time_increment: 0.0,
                    scan_time: 0.1,
                    range_min: 0.1,
                    range_max: 20.0,
                    ranges: vec![1.5, f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 25.0],
                    intensities: vec![],
                };
                put(&mut w, ids[0], t + 0.06, cdr(&s));
            }
        }
        w.finish().unwrap();
        w.into_inner().into_inner()
    }

    mod erased {
        pub trait Ser {
            fn bytes(&self) -> Vec<u8>;
        }
        impl<T: serde::Serialize> Ser for T {
            fn bytes(&self) -> Vec<u8> {
                cdr::serialize::<_, _, cdr::CdrLe>(self, cdr::Infinite).unwrap()
            }
        }
    }

    #[test]
    fn a_ros2_mcap_reads_back() {
        let bytes = ros2_mcap(5);
        let rec = read_mcap_bytes(&bytes, "r2.mcap").unwrap();
        assert_eq!(rec.topics["/scan"], ("sensor_msgs/msg/LaserScan".into(), 5));
        let log = assemble(&rec, &LogOptions::default()).unwrap();
        assert_eq!(log.lasers.len(), 5);
        assert_eq!(log.odom.len(), 6);
        let m = &log.lasers[2];
        assert!((m.scan.timestamp - 10.25).abs() < 1e-6);
        // Odometry at 10.25 s: half-way between x = 2 and x = 3.
        assert!((m.robot_pose.x - 2.5).abs() < 1e-6, "{:?}", m.robot_pose);
        let want = m.robot_pose.compose(&Pose2::new(0.3, -0.1, 0.5));
        assert!((m.laser_pose.x - want.x).abs() < 1e-9 && (m.laser_pose.y - want.y).abs() < 1e-9);
        assert!((m.laser_pose.theta - 0.5).abs() < 1e-9);
        assert_eq!((m.tv, m.rv), (10.0, 0.25));
        let s = &m.scan;
        assert_eq!((s.ranges.len(), s.range_min, s.range_max), (5, 0.1, 20.0));
        assert!((s.angle_min + 1.0).abs() < 1e-7 && (s.angle_increment - 0.5).abs() < 1e-7);
        assert_eq!(s.reading(0), Reading::Hit(1.5));
        assert_eq!(s.reading(1), Reading::Invalid);
        assert_eq!(s.reading(2), Reading::NoReturn);
        assert_eq!(s.reading(3), Reading::Invalid);
        assert_eq!(s.reading(4), Reading::NoReturn);
    }

    #[test]
    fn our_own_mcap_export_reads_back_as_its_carmen_log() {
        let s = crate::resolve("quick").unwrap();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("d");
        let fmts = [crate::Format::Carmen, crate::Format::Mcap];
        write_dataset_dir_quick(&s, &out, &fmts);
        let clf = crate::recordings::carmen::read_log(&out.join("scans.clf")).unwrap();
        let rec = read_mcap(&out.join("dataset.mcap")).unwrap();
        let topics: Vec<String> = rec.scans.keys().cloned().collect();
        assert_eq!(topics, ["/laser/front", "/laser/rear"]);
        let opts = LogOptions {
            scan_topic: Some(topics.join(",")),
            ..LogOptions::default()
        };
        let log = assemble(&rec, &opts).unwrap();
        assert_eq!(log.lasers.len(), clf.lasers.len());
        assert_eq!(log.instants().len(), clf.instants().len());
        for (a, b) in log.lasers.iter().zip(&clf.lasers) {
            assert_eq!(a.laser, b.laser);
            assert!((a.scan.timestamp - b.scan.timestamp).abs() < 1e-6);
            assert!((a.robot_pose.x - b.robot_pose.x).abs() < 1e-6);
            assert!((a.laser_pose.y - b.laser_pose.y).abs() < 1e-6);
            assert!((a.laser_pose.theta - b.laser_pose.theta).abs() < 1e-6);
            assert_eq!(a.scan.range_max, b.scan.range_max);
            assert!((a.scan.angle_increment - b.scan.angle_increment).abs() < 1e-9);
            for i in 0..a.scan.ranges.len() {
                assert_eq!(a.scan.reading(i), b.scan.reading(i), "beam {i}");
            }
        }
    }

    fn write_dataset_dir_quick(s: &crate::Scenario, out: &Path, fmts: &[crate::Format]) {
        crate::write_dataset_dir(s, s.seed, out, fmts, &mut |_, _| {}).unwrap();
    }

    #[test]
    fn truncated_and_corrupted_mcap_files_are_errors_naming_the_record() {
        let bytes = ros2_mcap(20);
        for cut in [
            0,
            4,
            8,
            30,
            bytes.len() / 3,
            bytes.len() / 2,
            bytes.len() - 3,
        ] {
            let e = read_mcap_bytes(&bytes[..cut], "cut.mcap")
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("cut.mcap: "), "{cut}: {e}");
            assert!(
                e.contains("record") || e.contains("header") || e.contains("message"),
                "{e}"
            );
        }
        let mut errors = 0;
        for at in (40..bytes.len() - 40).step_by(97) {
            let mut b = bytes.clone();
            for j in 0..4 {
                b[at + j] ^= 0x5A;
            }
            if let Err(e) = read_mcap_bytes(&b, "bad.mcap") {
                errors += 1;
                assert!(e.to_string().starts_with("bad.mcap: "), "{e}");
            }
        }
        assert!(errors > 0);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Any bytes decode to a message or to an error, never a panic.
        #[test]
        fn cdr_decoders_never_panic(data in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..300)) {
            let _ = laser_scan_cdr(&data, 0.0, 1);
            let _ = odometry_cdr(&data, 1);
            let _ = tf_cdr(&data, false);
            let _ = read_mcap_bytes(&data, "x.mcap");
        }
    }
}
