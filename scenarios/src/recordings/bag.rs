//! ROS 1 bags (format 2.0) as inputs: the `rosbag` crate walks the records, this module
//! decodes the ROS 1 serialisation of the messages the detector uses, into a
//! [`Recording`]:
//!
//! - `sensor_msgs/LaserScan`: the scans;
//! - `nav_msgs/Odometry`: odometry (pose and twist);
//! - `tf2_msgs/TFMessage` (and the older `tf/tfMessage`) on `/tf` and `/tf_static`: the
//!   frame tree (the laser's mounting, `odom -> base` odometry);
//! - `leg_tracker/Person` (Leigh et al.'s annotation type: a pose and an id): annotated people
//!   (`qftr convert --truth-topic`).
//!
//! ROS 1 serialisation is little-endian, packed, with `uint32`-prefixed strings and arrays and
//! `time` as two `uint32` (seconds, nanoseconds). Every read is bounds-checked: a truncated or
//! corrupted bag is an error naming the file and the record (chunk, message, topic), never a
//! panic. The bag must be indexed (closed by its recorder): a bag cut short loses its index, and
//! the error says so.

use std::collections::BTreeMap;
use std::path::Path;

use rosbag::{ChunkRecord, IndexRecord, MessageRecord, RosBag};

use crate::recordings::error::LogError;
use crate::recordings::recording::{
    RecordedPerson, RecordedPose, RecordedScan, RecordedTransform, Recording,
};
use crate::recordings::ros_messages::{self, Wire};

/// The first bytes of a ROS 1 bag.
pub const BAG_MAGIC: &[u8] = b"#ROSBAG V2.0\n";

/// A little-endian reader over one message's bytes.
pub(crate) struct Ros1<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Ros1<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }

    fn take(&mut self, n: usize, field: &str) -> Result<&'a [u8], String> {
        if self.buf.len() - self.pos < n {
            return Err(format!(
                "field `{field}`: needs {n} bytes, the message has {} left of {} (truncated?)",
                self.buf.len() - self.pos,
                self.buf.len()
            ));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn time(&mut self, field: &str) -> Result<f64, String> {
        let s = self.u32(field)?;
        let ns = self.u32(field)?;
        Ok(f64::from(s) + f64::from(ns) * 1e-9)
    }

    fn skip(&mut self, n: usize, field: &str) -> Result<(), String> {
        self.take(n, field).map(|_| ())
    }
}

impl Wire for Ros1<'_> {
    // seq (4 bytes), stamp (8), the two frame ids' lengths (4 each), 7 float64 (56).
    const MIN_TRANSFORM_BYTES: usize = 76;

    fn u32(&mut self, field: &str) -> Result<u32, String> {
        let b = self.take(4, field)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn f32(&mut self, field: &str) -> Result<f32, String> {
        Ok(f32::from_bits(self.u32(field)?))
    }

    fn f64(&mut self, field: &str) -> Result<f64, String> {
        let b = self.take(8, field)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(f64::from_le_bytes(a))
    }

    fn skip_f64s(&mut self, n: usize, field: &str) -> Result<(), String> {
        self.skip(n.saturating_mul(8), field)
    }

    fn string(&mut self, field: &str) -> Result<String, String> {
        let n = self.u32(field)? as usize;
        let b = self.take(n, field)?;
        Ok(String::from_utf8_lossy(b).into_owned())
    }

    fn f32s(&mut self, field: &str) -> Result<Vec<f32>, String> {
        let n = self.u32(field)? as usize;
        let b = self.take(n.saturating_mul(4), field)?;
        Ok(b.chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }

    /// `std_msgs/Header`: `(stamp, frame_id)`.
    fn header(&mut self) -> Result<(f64, String), String> {
        self.u32("header.seq")?;
        let stamp = self.time("header.stamp")?;
        let frame = self.string("header.frame_id")?;
        Ok((stamp, frame))
    }
}

/// Decodes a ROS 1 `sensor_msgs/LaserScan`.
pub(crate) fn laser_scan(
    data: &[u8],
    log_time: f64,
    record: usize,
) -> Result<RecordedScan, String> {
    ros_messages::laser_scan(Ros1::new(data), log_time, record)
}

/// Decodes a ROS 1 `nav_msgs/Odometry`.
pub(crate) fn odometry(data: &[u8], record: usize) -> Result<RecordedPose, String> {
    ros_messages::odometry(Ros1::new(data), record)
}

/// Decodes a ROS 1 `tf2_msgs/TFMessage`.
pub(crate) fn tf_message(data: &[u8], is_static: bool) -> Result<Vec<RecordedTransform>, String> {
    ros_messages::tf_message(Ros1::new(data), data.len(), is_static)
}

/// Decodes a `leg_tracker/Person` (`geometry_msgs/Pose pose`, `uint32 id`).
pub(crate) fn person(data: &[u8], time: f64) -> Result<RecordedPerson, String> {
    let mut r = Ros1::new(data);
    let p = r.pose("pose.position")?;
    let id = r.u32("id")?;
    Ok(RecordedPerson {
        time,
        id,
        x: p.x,
        y: p.y,
    })
}

/// The byte offsets the bag header gives: `(start of the chunk section, index_pos)`.
fn header_offsets(data: &[u8]) -> Option<(usize, usize)> {
    let mut r = Ros1::new(data);
    r.skip(BAG_MAGIC.len(), "").ok()?;
    let hlen = r.u32("").ok()? as usize;
    let header = r.take(hlen, "").ok()?;
    let dlen = r.u32("").ok()? as usize;
    r.skip(dlen, "").ok()?;
    let start = r.pos;
    let mut h = Ros1::new(header);
    while h.pos < header.len() {
        let n = h.u32("").ok()? as usize;
        let field = h.take(n, "").ok()?;
        if let Some(v) = field.strip_prefix(b"index_pos=")
            && v.len() == 8
        {
            let mut a = [0u8; 8];
            a.copy_from_slice(v);
            return Some((start, usize::try_from(u64::from_le_bytes(a)).ok()?));
        }
    }
    None
}

/// Reads a ROS 1 bag (see the module's opening comment).
pub fn read_bag(path: &Path) -> Result<Recording, LogError> {
    let file = path.display().to_string();
    // The header record is padded to 4 KiB; its first 64 KiB and the file's length say
    // whether the bag is whole. The rest is memory-mapped by the rosbag crate.
    let (data, len) = {
        use std::io::Read;
        let io = |source| LogError::Io {
            file: file.clone(),
            source,
        };
        let f = std::fs::File::open(path).map_err(io)?;
        let len = f.metadata().map_err(io)?.len();
        let mut head = Vec::new();
        f.take(1 << 16).read_to_end(&mut head).map_err(io)?;
        (head, usize::try_from(len).unwrap_or(usize::MAX))
    };
    let rec_err = |record: String, reason: String| LogError::Record {
        file: file.clone(),
        record,
        reason,
    };
    if !data.starts_with(BAG_MAGIC) {
        return Err(rec_err(
            "file header".into(),
            "not a ROS 1 bag (it does not start with `#ROSBAG V2.0`)".into(),
        ));
    }
    // The rosbag crate slices the chunk section by the header's `index_pos`: check it first,
    // so that a bag cut short is an error, not a panic.
    let (start, index_pos) = header_offsets(&data).ok_or_else(|| {
        rec_err(
            "bag header record".into(),
            "malformed or truncated (no valid `index_pos`)".into(),
        )
    })?;
    if index_pos == 0 || index_pos < start || index_pos > len {
        return Err(rec_err(
            "bag header record".into(),
            format!(
                "the index should start at byte {index_pos} but the file has {} bytes and its \
                 chunks start at byte {start}: the bag is truncated or was not closed \
                 (`rosbag reindex` repairs an unindexed bag)",
                len
            ),
        ));
    }
    drop(data);
    let bag = RosBag::new(path).map_err(|e| rec_err("bag header record".into(), e.to_string()))?;

    // Connections: from the index section (every connection of the bag), then the chunks.
    let mut conns: BTreeMap<u32, (String, String)> = BTreeMap::new();
    for (i, r) in bag.index_records().enumerate() {
        let r = r.map_err(|e| rec_err(format!("index record {}", i + 1), e.to_string()))?;
        if let IndexRecord::Connection(c) = r {
            conns.insert(c.id, (c.topic.to_string(), c.tp.to_string()));
        }
    }
    let mut out = Recording {
        file: file.clone(),
        ..Recording::default()
    };
    let mut number = 0usize;
    for (ci, chunk) in bag.chunk_records().enumerate() {
        let chunk =
            chunk.map_err(|e| rec_err(format!("chunk record {}", ci + 1), e.to_string()))?;
        let ChunkRecord::Chunk(chunk) = chunk else {
            continue;
        };
        for (mi, m) in chunk.messages().enumerate() {
            let m = m.map_err(|e| {
                rec_err(
                    format!("record {} of chunk record {}", mi + 1, ci + 1),
                    e.to_string(),
                )
            })?;
            let msg = match m {
                MessageRecord::Connection(c) => {
                    conns
                        .entry(c.id)
                        .or_insert_with(|| (c.topic.to_string(), c.tp.to_string()));
                    continue;
                }
                MessageRecord::MessageData(d) => d,
            };
            number += 1;
            let Some((topic, tp)) = conns.get(&msg.conn_id) else {
                return Err(rec_err(
                    format!("message {number} (chunk record {})", ci + 1),
                    format!(
                        "names connection {} that the bag never defines",
                        msg.conn_id
                    ),
                ));
            };
            let entry = out
                .topics
                .entry(topic.clone())
                .or_insert_with(|| (tp.clone(), 0));
            entry.1 += 1;
            let time = msg.time as f64 * 1e-9;
            let here = || format!("message {number} on {topic} ({tp})");
            let decoded = match tp.as_str() {
                "sensor_msgs/LaserScan" => laser_scan(msg.data, time, number).map(|s| {
                    out.scans.entry(topic.clone()).or_default().push(s);
                }),
                "nav_msgs/Odometry" => odometry(msg.data, number).map(|o| {
                    out.odom_types.insert(topic.clone(), tp.clone());
                    out.odometry.entry(topic.clone()).or_default().push(o);
                }),
                "tf2_msgs/TFMessage" | "tf/tfMessage" => {
                    tf_message(msg.data, topic == "/tf_static").map(|t| out.transforms.extend(t))
                }
                "leg_tracker/Person" => person(msg.data, time).map(|p| {
                    out.people.entry(topic.clone()).or_default().push(p);
                }),
                _ => Ok(()),
            };
            decoded.map_err(|reason| rec_err(here(), reason))?;
        }
    }
    Ok(out)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::recordings::assemble::{LogOptions, assemble};
    use qftr_core::scan::Reading;
    use std::path::PathBuf;
    use std::sync::OnceLock;

    /// The shared bag, unzipped once per test run (with the zip crate) into a temporary folder.
    pub(crate) fn shared_bag() -> &'static Path {
        static BAG: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
        let (_, p) = BAG.get_or_init(|| {
            let zip = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../shared/data/real/leigh-moving-1/general_tracking_moving_1.bag.zip");
            let dir = tempfile::tempdir().expect("tmp");
            let f = std::fs::File::open(&zip).expect("the shared bag's zip");
            let mut a = zip::ZipArchive::new(f).expect("a zip archive");
            a.extract(dir.path()).expect("unzip");
            let p = dir.path().join("general_tracking_moving_1.bag");
            (dir, p)
        });
        p
    }

    /// The bag read as a log matches the shared CARMEN conversion scan by scan: times, the
    /// laser's and the robot's poses (the conversion rounded them to 0.1 mm and 1e-6 rad), and
    /// every reading's REP 117 meaning and value, but for the bag's NaN readings, which the
    /// conversion wrote as no return and REP 117 reads as invalid.
    #[test]
    fn the_shared_bag_matches_its_carmen_conversion() {
        let rec = read_bag(shared_bag()).unwrap();
        assert_eq!(rec.topics["/scan"], ("sensor_msgs/LaserScan".into(), 873));
        let log = assemble(&rec, &LogOptions::default()).unwrap();
        let clf = crate::recordings::carmen::read_log(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../shared/data/real/leigh-moving-1/scans.clf"),
        )
        .unwrap();
        assert_eq!(log.lasers.len(), clf.lasers.len());
        let (mut nan, mut other) = (0, 0);
        for (a, b) in log.lasers.iter().zip(&clf.lasers) {
            assert!((a.scan.timestamp - b.scan.timestamp).abs() < 1e-6);
            for (p, q) in [(a.laser_pose, b.laser_pose), (a.robot_pose, b.robot_pose)] {
                assert!(
                    (p.x - q.x).abs() < 2e-4 && (p.y - q.y).abs() < 2e-4,
                    "{p:?} {q:?}"
                );
                assert!((p.theta - q.theta).abs() < 2e-5, "{p:?} {q:?}");
            }
            assert_eq!(a.scan.ranges.len(), b.scan.ranges.len());
            assert!((a.scan.angle_min - b.scan.angle_min).abs() < 1e-6);
            assert!((a.scan.angle_increment - b.scan.angle_increment).abs() < 1e-9);
            for i in 0..a.scan.ranges.len() {
                match (a.scan.reading(i), b.scan.reading(i)) {
                    (Reading::Hit(x), Reading::Hit(y)) => assert!((x - y).abs() < 5e-4),
                    (Reading::Invalid, Reading::NoReturn) if a.scan.ranges[i].is_nan() => nan += 1,
                    (x, y) if x == y => {}
                    _ => other += 1,
                }
            }
        }
        assert_eq!(other, 0);
        assert_eq!(nan, 40048);
        // Read as the conversion did, no reading differs.
        let opts = LogOptions {
            nan_is_no_return: true,
            ..LogOptions::default()
        };
        let log = assemble(&rec, &opts).unwrap();
        assert!(log.lasers.iter().zip(&clf.lasers).all(|(a, b)| {
            (0..a.scan.ranges.len()).all(|i| match (a.scan.reading(i), b.scan.reading(i)) {
                (Reading::Hit(x), Reading::Hit(y)) => (x - y).abs() < 5e-4,
                (x, y) => x == y,
            })
        }));
        // The mounting from /tf: 0.85 m ahead, 0.24 m left, turned 42.1 degrees.
        let m = &log.lasers[0];
        let mount = m.robot_pose.inverse().compose(&m.laser_pose);
        assert!((mount.x - 0.8503).abs() < 1e-3 && (mount.y - 0.2352).abs() < 1e-3);
        assert!((mount.theta.to_degrees() - 42.1).abs() < 0.01);
        assert_eq!(log.odom.len(), 11561);
        assert_eq!(rec.people["/ground_truth_people_tracks"].len(), 153);
    }

    /// Truncated and corrupted copies of a bag: errors naming the file and the record, never a
    /// panic.
    #[test]
    fn truncated_and_corrupted_bags_are_errors_naming_the_record() {
        let bytes = std::fs::read(shared_bag()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.bag");
        for cut in [0, 5, 13, 100, 4200, bytes.len() / 2, bytes.len() - 10] {
            std::fs::write(&p, &bytes[..cut]).unwrap();
            let e = read_bag(&p).unwrap_err().to_string();
            assert!(e.starts_with(&p.display().to_string()), "{cut}: {e}");
            assert!(e.contains("record") || e.contains("header"), "{cut}: {e}");
        }
        // Flipped bytes in the chunk section: an error or a reading, never a panic.
        let mut errors = 0;
        for (k, at) in [5_000usize, 70_000, 1_000_000, 9_000_000, 20_000_000]
            .iter()
            .enumerate()
        {
            let mut b = bytes.clone();
            for j in 0..8 {
                b[at + j] ^= 0xA5 ^ (k as u8);
            }
            std::fs::write(&p, &b).unwrap();
            if let Err(e) = read_bag(&p) {
                errors += 1;
                assert!(e.to_string().contains("bad.bag: "), "{e}");
            }
        }
        assert!(errors > 0);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Any bytes decode to a message or to an error naming a field.
        #[test]
        fn ros1_decoders_never_panic(data in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..200)) {
            for r in [
                laser_scan(&data, 0.0, 1).err(),
                odometry(&data, 1).err(),
                tf_message(&data, false).err(),
                person(&data, 0.0).err(),
            ].into_iter().flatten() {
                proptest::prop_assert!(r.starts_with("field `"), "{}", r);
            }
        }
    }
}
