//! `[building] kind = "mix"`: domain randomisation. Each seed draws its own world from the
//! scenario: the plan (a hall with clutter and wall features, or one of the generated
//! buildings, at a size drawn for its kind), the crowd (density, group sizes, standing
//! people, walking speed), the robot (speed of its moving phases, turn rate and
//! acceleration of its base) and the sensors (range noise, scan heights within 5 cm of the
//! rig's). Everything else (phases' durations, the rig's layout, artefacts) is the
//! scenario's. The draws come from their own stream of the seed, so a seed is one world.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::config::{BuildingKind, SimConfig};

/// The world of `cfg` (whose building kind is `mix`) drawn for one seed from `rng`.
pub(crate) fn draw(cfg: &SimConfig, rng: &mut ChaCha8Rng) -> SimConfig {
    let mut c = cfg.clone();
    let mut u = |lo: f64, hi: f64| rng.random_range(lo..hi);
    let pick = u(0.0, 5.0) as u32;
    let (kind, l, w) = match pick {
        0 => (BuildingKind::None, u(12.0, 40.0), u(3.0, 14.0)),
        1 => (BuildingKind::OfficeFloor, u(24.0, 40.0), u(12.0, 16.0)),
        2 => (BuildingKind::HospitalWard, u(30.0, 44.0), u(14.0, 18.0)),
        3 => (BuildingKind::Atrium, u(20.0, 36.0), u(16.0, 28.0)),
        _ => (BuildingKind::StationConcourse, u(36.0, 56.0), u(24.0, 36.0)),
    };
    c.building.kind = kind;
    c.hall.length_m = l;
    c.hall.width_m = w;
    if kind == BuildingKind::None {
        c.hall.opening_m = u(1.5, 3.0).min(w);
        c.hall.clutter_per_100m2 = if w > 5.0 { u(0.0, 6.0) } else { 0.0 };
        c.hall.wall_features_per_10m = u(0.0, 3.0);
    } else {
        c.hall.clutter_per_100m2 = 0.0;
        c.hall.wall_features_per_10m = 0.0;
    }
    let density = u(0.01, 0.05);
    c.crowd.people = ((l * w * density).round() as u32).clamp(2, 40);
    c.crowd.max_group_size = u(1.0, 7.0) as u32;
    c.crowd.standing = u(0.0, 4.0) as u32;
    c.crowd.speed_mean_mps = u(1.0, 1.5);
    let speed = u(0.25, 0.7);
    for p in &mut c.phase {
        if p.robot_speed_mps > 0.0 {
            p.robot_speed_mps = speed;
        }
    }
    c.route.max_turn_rate_dps = u(25.0, 90.0);
    c.route.max_accel_mps2 = u(0.3, 0.8);
    c.laser.range_noise_sd_m = u(0.005, 0.03);
    for r in &mut c.rig {
        r.height_m = (r.height_m + u(-0.05, 0.05)).max(0.1);
        r.range_noise_sd_m = None;
    }
    c
}
