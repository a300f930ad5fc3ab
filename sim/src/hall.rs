//! The hall builder: a [`Scene`] of the configured size with an opening at each end, its
//! clutter and wall features drawn from the seed, then the leg-scale clutter of
//! [`crate::clutter`] on top.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::clutter;
use crate::config::HallConfig;
use crate::scene::{Scene, StaticKind, make_object};

/// Builds the walls and draws the clutter; `robot_y` is the robot's lane (kept clear).
pub(crate) fn generate(cfg: &HallConfig, robot_y: f64, rng: &mut ChaCha8Rng) -> Scene {
    let (l, w) = (cfg.length_m, cfg.width_m);
    let mut scene = Scene {
        length_m: l,
        width_m: w,
        opening_m: cfg.opening_m,
        walls: vec![[[0.0, 0.0], [l, 0.0]], [[0.0, w], [l, w]]],
        objects: Vec::new(),
    };
    let (y_lo, y_hi) = scene.opening_y();
    for x in [0.0, l] {
        if y_lo > 1e-9 {
            scene.walls.push([[x, 0.0], [x, y_lo]]);
            scene.walls.push([[x, y_hi], [x, w]]);
        }
    }
    let wanted = cfg.clutter_wanted();
    let mut id = 0u32;
    for _ in 0..wanted {
        let kind = match rng.random_range(0..9u32) {
            0 | 1 => StaticKind::Pillar,
            2 | 3 => StaticKind::Table,
            4..=6 => StaticKind::Chair,
            7 => StaticKind::Bin,
            _ => StaticKind::Bench,
        };
        for _attempt in 0..200 {
            let Some(obj) = make_object(id, kind, rng, &scene) else {
                break;
            };
            if scene.placement_ok(&obj, robot_y) {
                scene.objects.push(obj);
                id += 1;
                break;
            }
        }
    }
    scene.add_wall_features(cfg, robot_y, rng);
    clutter::add_to_hall(&mut scene, cfg.clutter, robot_y, rng);
    scene
}
