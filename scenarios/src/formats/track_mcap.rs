//! Tracks in MCAP for Foxglove (`qftr track --mcap FILE`): a recording's scans with the
//! people tracker's confirmed tracks, so a person can watch the tracks over the scans.
//!
//! Channels (official Foxglove schemas, protobuf, as [`crate::formats::foxglove`]):
//! - `/laser/<k>` (`foxglove.LaserScan`): laser `k`'s scans in frame `laser_<k>`; no return
//!   is NaN ([`crate::formats::foxglove::NO_RETURN`]);
//! - `/tf` (`foxglove.FrameTransforms`): `odom -> laser_<k>`, the laser's pose in the
//!   recording's odometry frame (the tracks' frame when the detector ran on the log's
//!   odometry);
//! - `/tracks` (`foxglove.SceneUpdate`, frame `odom`): per confirmed track a translucent
//!   cylinder coloured by its identity when the person walks and grey when it stands, an arrow
//!   along its velocity, its id as text and `moving: true|false` in the entity's metadata;
//!   each update replaces the previous one.
//!
//! Log times are the messages' timestamps in nanoseconds.

use std::collections::BTreeMap;
use std::path::Path;

use foxglove::schemas::{
    ArrowPrimitive, FrameTransform, FrameTransforms, KeyValuePair, LaserScan, SceneEntity,
    SceneEntityDeletion, SceneUpdate, TextPrimitive, scene_entity_deletion,
};
use qftr_core::scan::{LaserScan as Scan, Pose2};

use crate::error::ScenarioError;
use crate::formats::foxglove::{McapOut, NO_RETURN, color, cylinder, pose, time};

/// One confirmed track at a laser message.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackMark {
    /// Identity.
    pub id: u64,
    /// Position in the odometry frame, metres.
    pub odom_xy: [f64; 2],
    /// Velocity in the odometry frame, m/s.
    pub velocity_xy: [f64; 2],
    /// Confidence in [0, 1] (the cylinder's opacity grows with it).
    pub confidence: f64,
    /// Whether the person walks (coloured by identity) or stands (grey).
    pub moving: bool,
}

/// The grey of a person standing.
const STANDING_RGB: [f64; 3] = [0.55, 0.55, 0.55];

/// One laser message with the tracks confirmed after it.
pub struct TrackFrame<'a> {
    /// The scan (`scan.laser` names the channel, `scan.timestamp` the time).
    pub scan: &'a Scan,
    /// The laser's pose in the odometry frame.
    pub laser_pose: Pose2,
    /// Confirmed tracks.
    pub tracks: &'a [TrackMark],
}

/// A colour per identity: hues spread by the golden angle, so neighbours differ.
fn id_color(id: u64, alpha: f64) -> [f64; 4] {
    let h = (id as f64 * 0.618_033_988_75).fract() * 6.0;
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    let (r, g, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    [0.15 + 0.85 * r, 0.15 + 0.85 * g, 0.15 + 0.85 * b, alpha]
}

fn track_entity(t: f64, m: &TrackMark) -> SceneEntity {
    let [x, y] = m.odom_xy;
    let [vx, vy] = m.velocity_xy;
    let speed = vx.hypot(vy);
    let alpha = 0.25 + 0.5 * m.confidence.clamp(0.0, 1.0);
    let rgba = if m.moving {
        id_color(m.id, alpha)
    } else {
        let [r, g, b] = STANDING_RGB;
        [r, g, b, alpha]
    };
    let arrows = if speed > 0.05 {
        vec![ArrowPrimitive {
            pose: Some(pose(x, y, 1.0, vy.atan2(vx))),
            shaft_length: speed,
            shaft_diameter: 0.04,
            head_length: 0.15,
            head_diameter: 0.12,
            color: color([rgba[0], rgba[1], rgba[2], 1.0]),
        }]
    } else {
        Vec::new()
    };
    SceneEntity {
        timestamp: Some(time(t)),
        frame_id: "odom".into(),
        id: format!("track-{}", m.id),
        cylinders: vec![cylinder(x, y, 0.85, 0.45, 1.7, rgba)],
        arrows,
        texts: vec![TextPrimitive {
            pose: Some(pose(x, y, 1.9, 0.0)),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: color([1.0, 1.0, 1.0, 1.0]),
            text: m.id.to_string(),
        }],
        metadata: vec![KeyValuePair {
            key: "moving".into(),
            value: m.moving.to_string(),
        }],
        ..SceneEntity::default()
    }
}

/// The Foxglove messages of one laser message: its scan (`/laser/<k>`), the laser's pose
/// (`/tf`) and the tracks (`/tracks`).
pub struct TrackMessages {
    /// `foxglove.LaserScan` in frame `laser_<k>`, no return as NaN.
    pub scan: LaserScan,
    /// `odom -> laser_<k>`.
    pub tf: FrameTransforms,
    /// The confirmed tracks, replacing the previous update.
    pub tracks: SceneUpdate,
}

/// The messages of `f`, for a file (`qftr track --mcap`) or a live view (`qftr live
/// --foxglove`).
pub fn track_messages(f: &TrackFrame) -> TrackMessages {
    let s = f.scan;
    let t = s.timestamp;
    let end = s.angle_min + s.angle_increment * s.ranges.len().saturating_sub(1) as f64;
    let scan = LaserScan {
        timestamp: Some(time(t)),
        frame_id: format!("laser_{}", s.laser),
        pose: Some(pose(0.0, 0.0, 0.0, 0.0)),
        start_angle: s.angle_min,
        end_angle: end,
        ranges: s
            .ranges
            .iter()
            .map(|&x| {
                if x.is_finite() && x >= s.range_min && x < s.range_max {
                    f64::from(x)
                } else {
                    NO_RETURN
                }
            })
            .collect(),
        intensities: Vec::new(),
    };
    let q = pose(f.laser_pose.x, f.laser_pose.y, 0.0, f.laser_pose.theta);
    let tf = FrameTransforms {
        transforms: vec![FrameTransform {
            timestamp: Some(time(t)),
            parent_frame_id: "odom".into(),
            child_frame_id: format!("laser_{}", s.laser),
            translation: q.position,
            rotation: q.orientation,
        }],
    };
    let tracks = SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: Some(time(t)),
            r#type: scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }],
        entities: f.tracks.iter().map(|m| track_entity(t, m)).collect(),
    };
    TrackMessages { scan, tf, tracks }
}

/// Writes `frames` to `path` (lasers `0..lasers`, each with its `range_max` in the channel's
/// metadata).
pub fn write_tracks_mcap<'a>(
    path: &Path,
    range_max: &[f32],
    frames: impl IntoIterator<Item = TrackFrame<'a>>,
) -> Result<(), ScenarioError> {
    let mut channels: Vec<(String, &'static str, BTreeMap<String, String>)> = range_max
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let meta = BTreeMap::from([("range_max".to_string(), r.to_string())]);
            (format!("/laser/{k}"), "foxglove.LaserScan", meta)
        })
        .collect();
    channels.push(("/tf".into(), "foxglove.FrameTransforms", BTreeMap::new()));
    channels.push(("/tracks".into(), "foxglove.SceneUpdate", BTreeMap::new()));
    let mut out = McapOut::create(path, channels)?;
    for f in frames {
        let t = f.scan.timestamp;
        let m = track_messages(&f);
        out.put(&format!("/laser/{}", f.scan.laser), t, &m.scan)?;
        out.put("/tf", t, &m.tf)?;
        out.put("/tracks", t, &m.tracks)?;
    }
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identities_get_distinct_opaque_colours() {
        let a = id_color(1, 0.5);
        let b = id_color(2, 0.5);
        assert!(a.iter().zip(&b).take(3).any(|(x, y)| (x - y).abs() > 0.2));
        assert!(a.iter().all(|v| (0.0..=1.0).contains(v)));
    }
}
