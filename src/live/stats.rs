//! Latency and counts of a live run: printed every `--stats N` seconds and at the end, and
//! written as JSON with `--stats-json FILE`.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use serde::Serialize;

use super::detector::Counts;

/// Latency percentiles, milliseconds.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Latency {
    /// Instants timed.
    pub n: usize,
    /// Median.
    pub p50_ms: f64,
    /// 99th percentile.
    pub p99_ms: f64,
    /// Largest.
    pub max_ms: f64,
}

impl Latency {
    /// The percentiles of `ms` (nearest rank).
    pub fn of(ms: &[f64]) -> Self {
        if ms.is_empty() {
            return Self::default();
        }
        let mut v = ms.to_vec();
        v.sort_by(f64::total_cmp);
        let rank = |q: f64| v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        Self {
            n: v.len(),
            p50_ms: rank(0.5),
            p99_ms: rank(0.99),
            max_ms: v[v.len() - 1],
        }
    }
}

/// What a live run reports.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Summary {
    /// Instants the readers received.
    pub received: u64,
    /// Instants processed and published.
    pub processed: u64,
    /// Instants dropped because the detector was behind.
    pub dropped: u64,
    /// Scans skipped, by cause (`bad_message`: a message that did not decode).
    pub bad: BTreeMap<String, u64>,
    /// Gaps that restarted the detector.
    pub gaps: u64,
    /// Errors of the outputs.
    pub sink_errors: u64,
    /// From a scan's arrival to its detections published.
    pub latency: Latency,
    /// Wall-clock seconds.
    pub wall_s: f64,
}

/// Collects latencies and prints the counts every `every` seconds.
pub struct Stats {
    start: Instant,
    every: Option<Duration>,
    last_print: Instant,
    all: Vec<f64>,
    window: Vec<f64>,
    sink_errors: u64,
    dropped: u64,
    counts: Counts,
}

impl Stats {
    /// Stats printed every `every` (never when `None`).
    pub fn new(every: Option<Duration>) -> Self {
        let now = Instant::now();
        Self {
            start: now,
            every,
            last_print: now,
            all: Vec::new(),
            window: Vec::new(),
            sink_errors: 0,
            dropped: 0,
            counts: Counts::default(),
        }
    }

    /// One instant published `d` after it arrived.
    pub fn latency(&mut self, d: Duration) {
        let ms = d.as_secs_f64() * 1e3;
        self.all.push(ms);
        self.window.push(ms);
    }

    /// An output failed.
    pub fn sink_error(&mut self, e: &anyhow::Error) {
        if self.sink_errors == 0 {
            eprintln!("warning: an output failed: {e:#}");
        }
        self.sink_errors += 1;
    }

    /// Updates the counts, and prints them when `every` has passed.
    pub fn tick(&mut self, dropped: u64, counts: &Counts) {
        self.dropped = dropped;
        self.counts = counts.clone();
        let Some(every) = self.every else { return };
        if self.last_print.elapsed() < every {
            return;
        }
        self.last_print = Instant::now();
        let l = Latency::of(&self.window);
        self.window.clear();
        eprintln!(
            "stats {:.0} s: processed {}, dropped {}, bad {}, gaps {}; latency p50 {:.2} ms p99 {:.2} ms ({} instants)",
            self.start.elapsed().as_secs_f64(),
            counts.instants,
            dropped,
            counts.bad_total(),
            counts.gaps,
            l.p50_ms,
            l.p99_ms,
            l.n
        );
    }

    /// The run's summary; `received` and `bad_messages` come from the readers.
    pub fn summary(&self, received: u64, bad_messages: u64) -> Summary {
        let mut bad: BTreeMap<String, u64> = self
            .counts
            .bad
            .iter()
            .map(|(b, n)| (b.name().to_string(), *n))
            .collect();
        if bad_messages > 0 {
            bad.insert("bad_message".into(), bad_messages);
        }
        Summary {
            received,
            processed: self.counts.instants,
            dropped: self.dropped,
            bad,
            gaps: self.counts.gaps,
            sink_errors: self.sink_errors,
            latency: Latency::of(&self.all),
            wall_s: self.start.elapsed().as_secs_f64(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_by_nearest_rank() {
        let v: Vec<f64> = (1..=200).map(f64::from).collect();
        let l = Latency::of(&v);
        assert_eq!(
            (l.n, l.p50_ms, l.p99_ms, l.max_ms),
            (200, 100.0, 198.0, 200.0)
        );
        assert_eq!(Latency::of(&[]), Latency::default());
        assert_eq!(Latency::of(&[3.0]).p99_ms, 3.0);
    }
}
