//! A recording as a live source: its instants at their own timing, `rate` times as fast
//! (`rate` 0: as fast as they can be pushed).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use qftr_scenarios::recordings::LaserLog;

use super::Arrival;
use super::queue::DropOldest;

/// Calls `each(i)` for every stamp of `stamps` (seconds, in order) at the wall-clock time it
/// is due: the first at once, each later one `(stamp - first) / rate` seconds after it; a
/// `rate` of 0 (or less) waits for nothing. Stops early, returning false, when `stop` is set.
pub fn pace(stamps: &[f64], rate: f64, stop: &AtomicBool, mut each: impl FnMut(usize)) -> bool {
    let start = Instant::now();
    let first = stamps.first().copied().unwrap_or(0.0);
    for (i, &t) in stamps.iter().enumerate() {
        if rate > 0.0 && t.is_finite() {
            let due = start + Duration::from_secs_f64(((t - first) / rate).max(0.0));
            loop {
                if stop.load(Ordering::Relaxed) {
                    return false;
                }
                let now = Instant::now();
                if now >= due {
                    break;
                }
                std::thread::sleep((due - now).min(Duration::from_millis(50)));
            }
        } else if stop.load(Ordering::Relaxed) {
            return false;
        }
        each(i);
    }
    true
}

/// Pushes every instant of `log` into `queue` at its time (see [`pace`]), then closes the
/// queue. Returns the instants pushed.
pub fn replay_into(
    log: &LaserLog,
    rate: f64,
    queue: &DropOldest<Arrival>,
    stop: &AtomicBool,
) -> u64 {
    let instants = log.instants();
    let stamps: Vec<f64> = instants
        .iter()
        .map(|i| i.scans.iter().map(|s| s.timestamp).fold(f64::NAN, f64::max))
        .collect();
    let mut pushed = 0;
    pace(&stamps, rate, stop, |i| {
        let inst = &instants[i];
        queue.push(Arrival {
            frame_ids: inst
                .scans
                .iter()
                .map(|s| super::recording_frame(s.laser))
                .collect(),
            scans: inst.scans.clone(),
            odom: inst.odom,
            arrived: Instant::now(),
        });
        pushed += 1;
    });
    queue.close();
    pushed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pacing_follows_the_stamps_and_stops_when_asked() {
        let stop = AtomicBool::new(false);
        let start = Instant::now();
        let mut at = Vec::new();
        assert!(pace(&[10.0, 10.02, 10.06], 2.0, &stop, |_| at
            .push(start.elapsed())));
        // 0, 10 and 30 ms at twice the speed.
        assert!(at[1] >= Duration::from_millis(10) && at[2] >= Duration::from_millis(30));
        let mut n = 0;
        assert!(pace(&[0.0, 100.0, 200.0], 0.0, &stop, |_| n += 1));
        assert_eq!(n, 3);
        stop.store(true, Ordering::Relaxed);
        assert!(!pace(&[0.0, 1.0], 1.0, &stop, |_| n += 1));
        assert_eq!(n, 3);
    }
}
