//! `qftr eval --log --truth --funnel`: what the funnel ([`qftr_bench::funnel`]) needs of each
//! laser message, gathered in the detector's per-instant callback
//! ([`super::super::detect::detect_log_patterns`]): the scan's valid end points, the
//! candidates of that laser's patterns with their best average `P_new` and DOF, and the
//! detections.

use super::super::detect::ScanOut;
use qftr_bench::funnel::{Candidate, Funnel, FunnelScan, Unit, scan_hits};
use qftr_bench::legs::Wedge;
use qftr_core::method::KnowledgeBase;
use qftr_core::pattern::Pattern;
use qftr_scenarios::recordings::LaserLog;
use std::collections::BTreeMap;

/// The funnel of a log, filled message by message.
pub struct FunnelRun<'a> {
    /// The counts so far.
    pub funnel: Funnel,
    truth: &'a BTreeMap<usize, Vec<[f64; 2]>>,
}

impl<'a> FunnelRun<'a> {
    /// An empty funnel following `truth` (the annotations per laser message, "don't care"
    /// ones already out).
    pub fn new(unit: Unit, wedge: Wedge, truth: &'a BTreeMap<usize, Vec<[f64; 2]>>) -> Self {
        Self {
            funnel: Funnel::new(unit, wedge),
            truth,
        }
    }

    /// Counts the annotations of one instant's messages, given its patterns.
    pub fn observe(
        &mut self,
        kb: &KnowledgeBase,
        log: &LaserLog,
        patterns: &[Pattern],
        msgs: &[ScanOut],
    ) {
        for m in msgs {
            let Some(annotations) = self.truth.get(&m.scan).filter(|a| !a.is_empty()) else {
                continue;
            };
            let hits = log
                .lasers
                .get(m.scan)
                .map(|l| scan_hits(&l.scan))
                .unwrap_or_default();
            // A pattern belongs to the laser whose beams make most of it, as its detection.
            let candidates: Vec<Candidate> = patterns
                .iter()
                .filter(|p| p.laser as usize == m.laser)
                .map(|p| Candidate {
                    xy: p.laser_xy,
                    best_pnew: p.best_summary().average_pnew,
                    dof: kb.best(p).0,
                })
                .collect();
            let detections: Vec<[f64; 2]> = m.detections.iter().map(|d| d.laser_xy).collect();
            self.funnel.add(&FunnelScan {
                annotations,
                hits: &hits,
                candidates: &candidates,
                detections: &detections,
            });
        }
    }
}
