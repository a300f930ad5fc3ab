//! The `[perception]` keys, read from `PerceptionParams`' own serialisation so that they follow
//! the perception crate, with a one-line doc for each of the paper's settings.

use qftr_core::perception::PerceptionParams;

use crate::keys::kind::{KeyDoc, KeyKind, f, int};

/// Keys of `[perception]`, read from `PerceptionParams::default()`'s serialisation (so they
/// follow the perception crate), with docs for the paper's settings. Their ranges are checked
/// by `PerceptionParams::check`.
pub fn perception_keys() -> Vec<KeyDoc> {
    let table = match toml::Table::try_from(PerceptionParams::default()) {
        Ok(t) => t,
        Err(_) => return Vec::new(),
    };
    let mut out = Vec::new();
    collect_perception(&table, "perception", &mut out);
    out
}

fn perception_doc(key: &str) -> &'static str {
    match key {
        "perception.cell_size_m" => "side of an occupancy-grid cell, metres",
        "perception.t_before" => "T_BEFORE: scans of history kept for P_new (t_b in 1..=t_before)",
        "perception.n_max" => "N_MAX: largest n_neighbors window of P_new (Eq. 2)",
        "perception.constant_velocity" => {
            "with scan matching, predict each pose by the last matched motion, not by odometry"
        }
        "perception.scan_matching" => {
            "correct odometry by scan matching (ICP) before updating the grid"
        }
        "perception.jump_m" => {
            "consecutive ranges further apart than this start a new run of the histogram, metres"
        }
        "perception.min_gap_m" => "smallest gap of a local minimum, metres",
        "perception.max_width_m" => "widest local minimum (first to last end point), metres",
        "perception.l_occ" => "log-odds added to a cell holding a beam's end point",
        "perception.l_free" => "log-odds added to a cell a beam crosses (negative)",
        "perception.hold_hits" => {
            "instants a cell keeps a hit from the beams that cross it (0: the paper's model; a thin furniture leg is then cleared by the beams beside it)"
        }
        "perception.grid_side_m" => {
            "side of the scrolling grid window, metres (0: twice the largest range plus 2 m)"
        }
        "perception.icp_max_iterations" => "ICP: most iterations",
        "perception.icp_max_correspondence_m" => "ICP: pairing distance of the first stage, metres",
        "perception.icp_final_correspondence_m" => {
            "ICP: pairing distance of the final stage, metres"
        }
        "perception.icp_min_correspondences" => {
            "ICP: fewest pairs for a correction (fewer keep the odometry)"
        }
        "perception.icp_prior_weight" => {
            "ICP: stiffness of the prior towards the odometry prediction"
        }
        "perception.icp_max_correction_m" => {
            "ICP: a correction moving the pose further than this is rejected, metres"
        }
        "perception.icp_max_correction_deg" => {
            "ICP: a correction turning the pose more than this is rejected, degrees"
        }
        "perception.icp_keyframe_m" => {
            "ICP: the key scan is replaced once the robot is this far from it, metres"
        }
        "perception.icp_keyframe_deg" => {
            "ICP: the key scan is replaced once the robot turned this much, degrees"
        }
        "perception.icp_unmoved_share" => {
            "ICP: a scan repeating the key scan on this share of its beams (within 0.05 m) keeps the pose, unmatched (0: always match)"
        }
        "perception.min_width_m" => "narrowest local minimum kept, metres (0: any)",
        "perception.max_range_m" => {
            "local minima farther than this from the laser give no pattern, metres (0: no limit)"
        }
        "perception.free_margin_m" => {
            "a hit clears free space up to this distance short of its end point, metres"
        }
        "perception.unseen_not_free" => {
            "a cell never observed t_b scans ago is not free (its P_new is 0), not P_occ 0.5"
        }
        "perception.still_m" => {
            "while the robot stays within this many metres (and still_deg) over t_before scans, unseen_not_free is off (0: never)"
        }
        "perception.still_deg" => "the heading part of still_m, degrees",
        "perception.no_return_free_m" => {
            "a no-return beam clears only its first metres (0: the whole max range)"
        }
        "perception.error_values" => {
            "a reading below range_min (a scanner's error value): unknown, no-return, or auto (a run at an end of the field of view is the robot's body, the rest no return)"
        }
        "perception.dwell_m" => {
            "with the target moving: a detection within this many metres of a place detected since more than dwell_s ago is dropped"
        }
        "perception.dwell_s" => {
            "how long one place may be detected before its detections are dropped, seconds (0, the default: never)"
        }
        "perception.dwell_gap_s" => "a place not detected for this long is forgotten, seconds",
        _ => "perception setting (see qftr_core::perception::PerceptionParams)",
    }
}

fn collect_perception(t: &toml::Table, prefix: &str, out: &mut Vec<KeyDoc>) {
    for (k, v) in t {
        let key = format!("{prefix}.{k}");
        let kind = match v {
            toml::Value::Float(_) => f(f64::MIN, f64::MAX),
            // Perception's counts are unsigned.
            toml::Value::Integer(_) => int(0, i64::MAX),
            toml::Value::Boolean(_) => KeyKind::Bool,
            toml::Value::String(_) => KeyKind::Str { nonempty: false },
            toml::Value::Table(inner) => {
                collect_perception(inner, &key, out);
                continue;
            }
            _ => continue,
        };
        let doc = perception_doc(&key).to_string();
        out.push(KeyDoc { key, kind, doc });
    }
}
