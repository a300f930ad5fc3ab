//! The tracker in simulation, scored with CLEAR-MOT against the simulator's true identities
//! (`qftr eval --scenario S --track`).
//!
//! Every frame goes through perception, the knowledge base and the tracker. From the first
//! frame with `T_BEFORE` frames of history on, the confirmed tracks are scored
//! ([`crate::clear_mot`]) against the walking people inside the hall within the lasers'
//! range (the people [`crate::person_sim::person_level`] counts, occluded ones included: a tracker
//! is expected to carry them), both in the robot's frame, with no bearing window.

use crate::clear_mot::{ClearMot, ClearMotScorer, Labelled};
use crate::person_sim::{PersonLevelError, SimRun};
use qftr_core::method::KnowledgeBase;
use qftr_core::track::occupancy::leg_detections;
use qftr_core::track::{TrackParamsError, Tracker, TrackerParams};
use qftr_scenarios::Scenario;
use serde::{Deserialize, Serialize};

/// CLEAR-MOT of the tracker on one simulated run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimTracking {
    /// The figures.
    pub clear_mot: ClearMot,
    /// Share of the people present matched to a track: `1 - misses / objects`.
    pub track_recall: f64,
    /// Frames simulated.
    pub frames: usize,
}

impl From<TrackParamsError> for PersonLevelError {
    fn from(e: TrackParamsError) -> Self {
        PersonLevelError::Perception(e.to_string())
    }
}

/// Tracks people on a simulation of `s` with `seed`, with `kb` (its perception settings
/// when it has them, else the scenario's) and the tracker settings `tp`.
pub fn track_simulation(
    s: &Scenario,
    seed: u64,
    kb: &KnowledgeBase,
    tp: &TrackerParams,
) -> Result<SimTracking, PersonLevelError> {
    let SimRun {
        mut sim,
        mut perception,
        scored,
        mut dwell,
    } = SimRun::new(s, seed, kb)?;
    let warmup = perception.params().t_before;
    let mut tracker = Tracker::new(tp.clone())?;
    let mut scorer = ClearMotScorer::new();
    let mut frames = 0;
    while let Some(f) = sim.next_frame() {
        frames += 1;
        perception
            .update(&f.scans, f.odom)
            .map_err(|e| PersonLevelError::Perception(e.to_string()))?;
        let patterns = perception.patterns();
        let detected = dwell.detect(kb, f.time, &patterns);
        let points: Vec<[f64; 2]> = patterns
            .iter()
            .zip(&detected)
            .filter(|(_, d)| **d)
            .map(|(p, _)| p.odom_xy)
            .collect();
        let legs = leg_detections(perception.grid(), &points, tp);
        tracker.update(f.time, &legs);
        if f.index < warmup {
            continue;
        }
        let from_odom = perception.pose().inverse();
        let tracks: Vec<Labelled> = tracker
            .reported()
            .iter()
            .map(|t| Labelled {
                id: t.id,
                xy: from_odom.transform_point(t.odom_xy),
            })
            .collect();
        let people: Vec<Labelled> = scored
            .people(&f)
            .map(|(p, xy)| Labelled {
                id: u64::from(p.id),
                xy,
            })
            .collect();
        scorer.scan(&tracks, &people, None);
    }
    let clear_mot = scorer.figures();
    let track_recall = if clear_mot.objects > 0 {
        1.0 - clear_mot.misses as f64 / clear_mot.objects as f64
    } else {
        f64::NAN
    };
    Ok(SimTracking {
        clear_mot,
        track_recall,
        frames,
    })
}

/// The tracking figures of one sweep job (`sweep.json` rows): undefined figures (no person
/// present, no match) are absent rather than NaN, so rows compare and read back exactly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackingFigures {
    /// CLEAR-MOT accuracy.
    pub mota: Option<f64>,
    /// CLEAR-MOT precision, metres.
    pub motp_m: Option<f64>,
    /// Share of the people present matched to a track.
    pub track_recall: Option<f64>,
    /// ID switches.
    pub id_switches: usize,
    /// False positives.
    pub fp: usize,
    /// Misses.
    pub misses: usize,
    /// People present over the frames scored.
    pub objects: usize,
}

impl From<&SimTracking> for TrackingFigures {
    fn from(t: &SimTracking) -> Self {
        let def = |v: f64| v.is_finite().then_some(v);
        Self {
            mota: def(t.clear_mot.mota),
            motp_m: def(t.clear_mot.motp_m),
            track_recall: def(t.track_recall),
            id_switches: t.clear_mot.id_switches,
            fp: t.clear_mot.fp,
            misses: t.clear_mot.misses,
            objects: t.clear_mot.objects,
        }
    }
}
