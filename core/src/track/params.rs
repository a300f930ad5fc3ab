//! The tracker's settings, every one named, documented and checked ([`TrackerParams::check`]).
//!
//! Defaults follow Leigh et al.'s leg_tracker (ICRA 2015) where it has an equivalent (legs
//! within 0.5 m pair into a person, a constant-velocity model with white-noise acceleration, a
//! Mahalanobis gate, confirmation and deletion by counts, no track started on long-occupied
//! cells). The counts and noise levels were chosen in simulation only, never on a real
//! recording's annotations: a KB trained on `scenarios/files/wheelchair.toml` (seed 1),
//! CLEAR-MOT summed over seeds 2-7, confirmation 2-of-3 ... 5-of-7, coasting 1-12 scans, the
//! occupancy cue on and off, then the noise levels; the rule was the strictest confirmation
//! within half a MOTA point of the best (real detectors make more false positives than the
//! simulated one), then the best noise levels for it. leg_tracker's travel cue
//! (`confirm_travel_m` 0.25 or 0.5 m) cost 0.5-1.8 MOTA points there, so it is off.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A setting of [`TrackerParams`] out of its domain.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum TrackParamsError {
    /// A length, noise level or time must be finite and positive (`confirm_travel_m`: not
    /// negative).
    #[error(
        "tracker setting `{name}` must be finite and > 0 (>= 0 for confirm_travel_m), got {value}"
    )]
    NotPositive {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A count must be at least 1.
    #[error("tracker setting `{name}` must be >= 1, got {value}")]
    ZeroCount {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: usize,
    },
    /// Confirmation needs `confirm_hits <= confirm_window <= 64`.
    #[error(
        "tracker settings need confirm_hits <= confirm_window <= 64, got confirm_hits {hits} and confirm_window {window}"
    )]
    Window {
        /// `confirm_hits`.
        hits: usize,
        /// `confirm_window`.
        window: usize,
    },
    /// A probability must lie in (0.5, 1).
    #[error("tracker setting `occupied_p` must lie in (0.5, 1), got {0}")]
    Probability(f32),
}

/// Settings of the people tracker.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerParams {
    /// Two leg detections closer than this (metres) are one person, at their mean; a leg with
    /// no partner within it is a person alone (leg_tracker's 0.5 m).
    pub pair_m: f64,
    /// Standard deviation of the white-noise acceleration of the constant-velocity model,
    /// m/s^2 (how fast people change velocity).
    pub accel_sd: f64,
    /// Standard deviation of a person's measured position, metres, per axis.
    pub measurement_sd_m: f64,
    /// Standard deviation of the velocity of a new track, m/s, per axis (it starts at rest).
    pub initial_velocity_sd: f64,
    /// Gate on the squared Mahalanobis distance of a detection to a track's predicted
    /// position (chi-square with 2 degrees of freedom: 9.21 keeps 99 % of true detections).
    pub gate_mahalanobis2: f64,
    /// Gate in metres as well: a detection farther than this from a track's prediction is
    /// never its detection, however uncertain the track.
    pub gate_m: f64,
    /// A track is confirmed once it has been detected on `confirm_hits` of its last
    /// `confirm_window` scans (the M of "M of N").
    pub confirm_hits: usize,
    /// The N of "M of N": scans over which hits are counted; a track not confirmed after
    /// this many scans is deleted.
    pub confirm_window: usize,
    /// A track is confirmed only once its position has moved this far (metres) from where
    /// it started (leg_tracker's cue: legs become a person after travelling 0.5 m together;
    /// people walk, clutter does not). 0 switches the cue off.
    pub confirm_travel_m: f64,
    /// A confirmed track is deleted after this many scans in a row without a detection
    /// (it coasts on its prediction until then: short occlusions).
    pub max_misses: usize,
    /// A confirmed track is reported while it has missed at most this many scans in a row.
    pub report_misses: usize,
    /// Speeds above this (m/s) are clipped: nobody in an indoor hall walks faster.
    pub max_speed: f64,
    /// A detection starts no track when a grid cell around it has had `P_occ` at or above
    /// `occupied_p` for each of the last `occupied_scans` instants (a static object).
    pub occupied_p: f32,
    /// See [`TrackerParams::occupied_p`] (at most the grid's `t_before`; 0 switches the cue
    /// off).
    pub occupied_scans: usize,
    /// Time step (s) used when two scans carry the same or decreasing timestamps.
    pub fallback_dt: f64,
    /// A detection on a long-occupied cell (a person who has stood there, or a static
    /// object) starts a track when this is above 0, and that track is confirmed only after
    /// this many hits in a row (it dies at its first miss before): a person standing from
    /// the start becomes a track, with high confidence. 0 (the default, and the target
    /// `moving`'s): such a detection starts no track.
    #[serde(skip_serializing_if = "is_zero")]
    pub still_start_hits: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl Default for TrackerParams {
    fn default() -> Self {
        Self {
            pair_m: 0.5,
            accel_sd: 0.8,
            measurement_sd_m: 0.2,
            initial_velocity_sd: 0.8,
            gate_mahalanobis2: 9.21,
            gate_m: 1.0,
            confirm_hits: 3,
            confirm_window: 4,
            confirm_travel_m: 0.0,
            max_misses: 6,
            report_misses: 6,
            max_speed: 2.5,
            occupied_p: 0.7,
            occupied_scans: 8,
            fallback_dt: 0.1,
            still_start_hits: 0,
        }
    }
}

/// [`TrackerParams::still_start_hits`] of the target `people`: 10 scans in a row (1.3 s at
/// 7.5 Hz, 1 s at 10 Hz).
pub const PEOPLE_STILL_START_HITS: usize = 10;

impl TrackerParams {
    /// The defaults for a detector of `target`: with `people`, a person standing on a
    /// long-occupied cell may start a track ([`PEOPLE_STILL_START_HITS`]).
    pub fn for_target(target: crate::target::Target) -> Self {
        Self {
            still_start_hits: if target.is_moving() {
                0
            } else {
                PEOPLE_STILL_START_HITS
            },
            ..Self::default()
        }
    }
}

impl TrackerParams {
    /// Checks every setting's domain.
    pub fn check(&self) -> Result<(), TrackParamsError> {
        let positive = [
            ("pair_m", self.pair_m),
            ("accel_sd", self.accel_sd),
            ("measurement_sd_m", self.measurement_sd_m),
            ("initial_velocity_sd", self.initial_velocity_sd),
            ("gate_mahalanobis2", self.gate_mahalanobis2),
            ("gate_m", self.gate_m),
            ("max_speed", self.max_speed),
            ("fallback_dt", self.fallback_dt),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(TrackParamsError::NotPositive { name, value });
            }
        }
        for (name, value) in [
            ("confirm_hits", self.confirm_hits),
            ("confirm_window", self.confirm_window),
            ("max_misses", self.max_misses),
        ] {
            if value == 0 {
                return Err(TrackParamsError::ZeroCount { name, value });
            }
        }
        if !(self.confirm_travel_m.is_finite() && self.confirm_travel_m >= 0.0) {
            return Err(TrackParamsError::NotPositive {
                name: "confirm_travel_m",
                value: self.confirm_travel_m,
            });
        }
        if self.still_start_hits > 64 {
            return Err(TrackParamsError::Window {
                hits: self.still_start_hits,
                window: 64,
            });
        }
        if self.confirm_hits > self.confirm_window || self.confirm_window > 64 {
            return Err(TrackParamsError::Window {
                hits: self.confirm_hits,
                window: self.confirm_window,
            });
        }
        if !(self.occupied_p > 0.5 && self.occupied_p < 1.0) {
            return Err(TrackParamsError::Probability(self.occupied_p));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_each_bad_setting_is_named() {
        assert_eq!(TrackerParams::default().check(), Ok(()));
        let p = TrackerParams {
            gate_m: f64::NAN,
            ..Default::default()
        };
        assert!(matches!(
            p.check(),
            Err(TrackParamsError::NotPositive { name: "gate_m", .. })
        ));
        let p = TrackerParams {
            confirm_hits: 7,
            confirm_window: 6,
            ..Default::default()
        };
        assert_eq!(
            p.check(),
            Err(TrackParamsError::Window { hits: 7, window: 6 })
        );
        let p = TrackerParams {
            max_misses: 0,
            ..Default::default()
        };
        assert!(p.check().unwrap_err().to_string().contains("max_misses"));
        let p = TrackerParams {
            occupied_p: 0.4,
            ..Default::default()
        };
        assert_eq!(p.check(), Err(TrackParamsError::Probability(0.4)));
    }
}
