//! Synthetic scenes (segments and circles) and noise-free scans of them, for the tests of the
//! front end, the grid, segmentation and ICP (test-only: not part of the library).

use crate::scan::{LaserMount, LaserScan, Pose2};

/// Walls as segments and legs or posts as circles, in the odometry frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Wall segments `[a, b]`.
    pub segments: Vec<[[f64; 2]; 2]>,
    /// Circles `(centre, radius)`.
    pub circles: Vec<([f64; 2], f64)>,
}

impl Scene {
    /// A rectangular hall `[x0, x1] x [y0, y1]`.
    pub fn hall(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Self {
            segments: vec![
                [[x0, y0], [x1, y0]],
                [[x1, y0], [x1, y1]],
                [[x1, y1], [x0, y1]],
                [[x0, y1], [x0, y0]],
            ],
            circles: Vec::new(),
        }
    }

    /// A corridor 3 m wide from x = -4 to x = 8 with end walls, door recesses and a
    /// square pillar: enough structure to fix every degree of freedom of a scan match.
    pub fn corridor() -> Self {
        let mut segments = vec![
            [[-4.0, -1.5], [2.0, -1.5]],
            [[2.0, -1.5], [2.0, -2.0]],
            [[2.0, -2.0], [3.0, -2.0]],
            [[3.0, -2.0], [3.0, -1.5]],
            [[3.0, -1.5], [8.0, -1.5]],
            [[-4.0, 1.5], [5.0, 1.5]],
            [[5.0, 1.5], [5.0, 2.2]],
            [[5.0, 2.2], [6.2, 2.2]],
            [[6.2, 2.2], [6.2, 1.5]],
            [[6.2, 1.5], [8.0, 1.5]],
            [[8.0, -1.5], [8.0, 1.5]],
            [[-4.0, -1.5], [-4.0, 1.5]],
        ];
        let (cx, cy, h) = (4.0, 0.6, 0.15);
        segments.push([[cx - h, cy - h], [cx + h, cy - h]]);
        segments.push([[cx + h, cy - h], [cx + h, cy + h]]);
        segments.push([[cx + h, cy + h], [cx - h, cy + h]]);
        segments.push([[cx - h, cy + h], [cx - h, cy - h]]);
        Self {
            segments,
            circles: Vec::new(),
        }
    }

    /// The range from `o` along the unit direction `d` to the nearest obstacle within
    /// `max`.
    pub fn cast(&self, o: [f64; 2], d: [f64; 2], max: f64) -> Option<f64> {
        let mut best: Option<f64> = None;
        let mut keep = |t: f64| {
            if t > 1e-9 && t < max && best.is_none_or(|b| t < b) {
                best = Some(t);
            }
        };
        for s in &self.segments {
            let (a, b) = (s[0], s[1]);
            let e = [b[0] - a[0], b[1] - a[1]];
            let den = d[0] * e[1] - d[1] * e[0];
            if den.abs() < 1e-12 {
                continue;
            }
            let w = [a[0] - o[0], a[1] - o[1]];
            let t = (w[0] * e[1] - w[1] * e[0]) / den;
            let u = (w[0] * d[1] - w[1] * d[0]) / den;
            if (0.0..=1.0).contains(&u) {
                keep(t);
            }
        }
        for &(c, r) in &self.circles {
            let w = [o[0] - c[0], o[1] - c[1]];
            let b = w[0] * d[0] + w[1] * d[1];
            let disc = b * b - (w[0] * w[0] + w[1] * w[1] - r * r);
            if disc >= 0.0 {
                keep(-b - disc.sqrt());
            }
        }
        best
    }

    /// A noise-free scan of `beams` beams from `angle_min` in steps of `increment` by the
    /// laser `laser` mounted at `mount` on a robot at `robot`; misses read `range_max`.
    #[allow(clippy::too_many_arguments)]
    pub fn scan(
        &self,
        laser: usize,
        mount: &LaserMount,
        robot: Pose2,
        angle_min: f64,
        increment: f64,
        beams: usize,
        range_max: f32,
    ) -> LaserScan {
        let pose = robot.compose(&mount.pose());
        let ranges = (0..beams)
            .map(|i| {
                let a = pose.theta + angle_min + i as f64 * increment;
                self.cast([pose.x, pose.y], [a.cos(), a.sin()], range_max as f64)
                    .map_or(range_max, |r| r as f32)
            })
            .collect();
        LaserScan {
            laser,
            timestamp: 0.0,
            angle_min,
            angle_increment: increment,
            range_min: 0.02,
            range_max,
            ranges,
        }
    }
}

/// The paper's rig: a front laser at 40 cm facing forward and a rear one at 60 cm facing
/// backward, 180 degrees each.
pub fn paper_rig() -> Vec<LaserMount> {
    vec![
        LaserMount {
            x: 0.2,
            y: 0.0,
            yaw: 0.0,
            height: 0.4,
        },
        LaserMount {
            x: -0.2,
            y: 0.0,
            yaw: std::f64::consts::PI,
            height: 0.6,
        },
    ]
}

/// Both scans of [`paper_rig`] (361 beams of 0.5 degrees, 8 m) of `scene` from `robot`.
pub fn paper_scans(scene: &Scene, robot: Pose2) -> Vec<LaserScan> {
    let inc = 0.5f64.to_radians();
    paper_rig()
        .iter()
        .enumerate()
        .map(|(l, m)| scene.scan(l, m, robot, -std::f64::consts::FRAC_PI_2, inc, 361, 8.0))
        .collect()
}
