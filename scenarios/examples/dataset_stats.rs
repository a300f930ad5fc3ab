//! Prints the size of a scenario's data set: moving and static patterns per phase, for one or
//! more seeds (used to calibrate `dataset.sample_every`).
//!
//! `cargo run --release -p qftr-scenarios --example dataset_stats -- paper-hall 1 2 3`

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "paper-hall".into());
    let seeds: Vec<u64> = args.filter_map(|a| a.parse().ok()).collect();
    let s = match qftr_scenarios::resolve(&name) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let seeds = if seeds.is_empty() {
        vec![s.seed]
    } else {
        seeds
    };
    // Frames follow the fastest laser.
    let rate = s
        .sim
        .rig
        .iter()
        .map(|r| qftr_scenarios::effective_laser(&s.sim, r).rate_hz)
        .fold(0.0, f64::max);
    for seed in seeds {
        let t = std::time::Instant::now();
        let built = match qftr_scenarios::build_dataset(&s, seed, &mut |_, _| {}) {
            Ok(b) => b,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        };
        // Frames of each phase.
        let mut bounds = Vec::new();
        let mut end = 0.0;
        for p in &s.sim.phase {
            end += p.duration_s;
            bounds.push((end * rate).round() as usize);
        }
        let mut per_phase = vec![(0usize, 0usize); bounds.len()];
        for p in &built.dataset.patterns {
            let k = bounds
                .iter()
                .position(|&b| p.scan < b)
                .unwrap_or(bounds.len() - 1);
            if p.moving {
                per_phase[k].0 += 1;
            } else {
                per_phase[k].1 += 1;
            }
        }
        println!(
            "{name} seed {seed}: {} moving, {} static over {} sampled of {} frames (sample_every {}); per phase (moving, static): {:?}; {:.1} s",
            built.dataset.moving(),
            built.dataset.static_count(),
            built.sampled_scans,
            built.scans,
            s.dataset.sample_every,
            per_phase,
            t.elapsed().as_secs_f64()
        );
    }
}
