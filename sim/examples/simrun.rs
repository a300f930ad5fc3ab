//! Runs a scenario's default configuration and prints throughput and a few statistics.
use qftr_sim::{BeamLabel, SimConfig, Simulation};

fn main() {
    let cfg = SimConfig::default();
    let seed = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let t0 = std::time::Instant::now();
    let mut sim = Simulation::new(&cfg, seed).expect("valid default config");
    let mut frames = 0;
    let mut leg_beams = 0usize;
    let mut max_people = 0;
    let mut last = None;
    let (mut sep_max, mut sep_sum, mut sep_n, mut slow, mut walker_samples) =
        (0.0f64, 0.0, 0usize, 0usize, 0usize);
    let mut ids = std::collections::BTreeSet::new();
    while let Some(f) = sim.next_frame() {
        frames += 1;
        leg_beams += f
            .labels
            .iter()
            .flatten()
            .filter(|l| matches!(l, BeamLabel::Leg { .. }))
            .count();
        max_people = max_people.max(f.people.len());
        for p in f.people.iter().filter(|p| !p.standing) {
            let l: Vec<_> = p.legs.iter().filter(|l| l.laser == 0).collect();
            if l.len() == 2 {
                let d = (l[0].position[0] - l[1].position[0])
                    .hypot(l[0].position[1] - l[1].position[1]);
                sep_max = sep_max.max(d);
                sep_sum += d;
                sep_n += 1;
            }
            if p.velocity[0].hypot(p.velocity[1]) < 0.3 {
                slow += 1;
            }
            walker_samples += 1;
            ids.insert(p.id);
        }
        if frames % 100 == 0 {
            let walking = f.people.iter().filter(|p| !p.standing).count();
            let mean_speed: f64 = f
                .people
                .iter()
                .map(|p| p.velocity[0].hypot(p.velocity[1]))
                .sum::<f64>()
                / walking.max(1) as f64;
            println!(
                "t={:.1} people={} speed={:.2} true=({:.2},{:.2},{:.3}) odom=({:.2},{:.2},{:.3})",
                f.time,
                f.people.len(),
                mean_speed,
                f.true_pose.x,
                f.true_pose.y,
                f.true_pose.theta,
                f.odom.x,
                f.odom.y,
                f.odom.theta
            );
        }
        last = Some(f);
    }
    let wall = t0.elapsed().as_secs_f64();
    println!(
        "frames={frames} leg beams/frame={:.1} max people={max_people} wall={wall:.3}s ratio={:.0}x",
        leg_beams as f64 / frames as f64,
        sim.duration_s() / wall
    );
    let _ = last;
    println!(
        "leg separation at 40 cm: mean {:.3} max {:.3}; walkers slower than 0.3 m/s: {:.1} %; people seen: {}",
        sep_sum / sep_n.max(1) as f64,
        sep_max,
        100.0 * slow as f64 / walker_samples.max(1) as f64,
        ids.len()
    );
    println!(
        "objects: {:?}",
        sim.scene()
            .objects
            .iter()
            .map(|o| o.kind)
            .collect::<Vec<_>>()
    );
}
