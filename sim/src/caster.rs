//! A laser caster specialised for the hall: each target (a leg disc, a clutter part, a wall
//! face) is intersected only with the beams inside the angular span it covers from the
//! laser, analytically in `f64`. It sees the same scene as rapier's query pipeline with the
//! laser's layer filter (tests compare the two beam for beam) at a fraction of the cost.

use std::f64::consts::TAU;

use crate::frame::BeamLabel;
use crate::geom::Shape2;

/// Something a laser can hit, with the label its beams get.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Target {
    pub(crate) shape: Shape2,
    pub(crate) label: BeamLabel,
}

/// A laser layer's static targets with a uniform grid over them, so that a scan visits only
/// the targets within its range: its cost does not grow with the size of the plan.
pub(crate) struct StaticTargets {
    targets: Vec<Target>,
    /// `None` for a few targets (all are visited).
    grid: Option<crate::spatial::Buckets>,
}

/// Below this many targets a scan visits them all.
const GRID_FROM: usize = 64;
/// Side of a grid cell, metres.
const GRID_CELL: f64 = 2.0;

impl StaticTargets {
    pub(crate) fn new(targets: Vec<Target>) -> Self {
        let grid = (targets.len() >= GRID_FROM).then(|| {
            let boxes: Vec<[f64; 4]> = targets
                .iter()
                .map(|t| crate::spatial::bbox(&t.shape))
                .collect();
            crate::spatial::Buckets::new(&boxes, GRID_CELL, 0.0)
        });
        StaticTargets { targets, grid }
    }

    /// Every target, in order.
    #[cfg(test)]
    pub(crate) fn iter(&self) -> impl Iterator<Item = &Target> {
        self.targets.iter()
    }

    /// The targets that may be within `range` of `origin`, in their order (`scratch` holds
    /// their indices).
    pub(crate) fn near<'a>(
        &'a self,
        origin: [f64; 2],
        range: f64,
        scratch: &'a mut Vec<u32>,
    ) -> Box<dyn Iterator<Item = &'a Target> + 'a> {
        match &self.grid {
            None => Box::new(self.targets.iter()),
            Some(g) => {
                g.within(origin, range, scratch);
                Box::new(scratch.iter().map(|k| &self.targets[*k as usize]))
            }
        }
    }
}

/// The beams of one scan: origin, unit directions (world frame) and range limit.
pub(crate) struct Beams<'a> {
    pub(crate) origin: [f64; 2],
    /// World bearing of beam 0.
    pub(crate) first: f64,
    pub(crate) increment: f64,
    pub(crate) dirs: &'a [[f64; 2]],
    pub(crate) max_range: f64,
}

/// Casts every beam against `targets`; `hits[i]` becomes the nearest hit of beam `i` within
/// `max_range` (or `None`). Targets are visited in order and a later target wins only when
/// strictly nearer.
#[cfg(test)]
pub(crate) fn cast<'t>(
    beams: &Beams<'_>,
    targets: impl IntoIterator<Item = &'t Target>,
    hits: &mut Vec<Option<(f64, BeamLabel)>>,
) {
    hits.clear();
    cast_onto(beams, targets, hits);
}

/// Casts every beam against `targets` onto the hits already found (`hits` of another length
/// is started afresh): a target replaces a beam's hit only when strictly nearer.
pub(crate) fn cast_onto<'t>(
    beams: &Beams<'_>,
    targets: impl IntoIterator<Item = &'t Target>,
    hits: &mut Vec<Option<(f64, BeamLabel)>>,
) {
    let n = beams.dirs.len();
    if hits.len() != n {
        hits.clear();
        hits.resize(n, None);
    }
    if n == 0 {
        return;
    }
    let inc = beams.increment;
    let last = (n - 1) as i64;
    let test = |i: usize, t: &Target, hits: &mut Vec<Option<(f64, BeamLabel)>>| {
        let best = hits[i].map_or(beams.max_range, |h| h.0);
        if let Some(d) = t.shape.ray(beams.origin, beams.dirs[i], best)
            && hits[i].is_none_or(|h| d < h.0)
        {
            hits[i] = Some((d, t.label));
        }
    };
    for t in targets {
        match t.shape.angular_span(beams.origin) {
            None => (0..n).for_each(|i| test(i, t, hits)),
            Some((lo, hi)) => {
                let start = (lo - beams.first).rem_euclid(TAU);
                let width = hi - lo;
                for s in [start, start - TAU] {
                    let i0 = ((s / inc).floor() as i64).max(0);
                    let i1 = (((s + width) / inc).ceil() as i64).min(last);
                    for i in i0..=i1 {
                        test(i as usize, t, hits);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dirs(first: f64, inc: f64, n: usize) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let a = first + i as f64 * inc;
                [a.cos(), a.sin()]
            })
            .collect()
    }

    #[test]
    fn span_culling_equals_brute_force() {
        let inc = 0.5f64.to_radians();
        let first = 2.5; // wraps past pi
        let d = dirs(first, inc, 721);
        let beams = Beams {
            origin: [0.3, -0.2],
            first,
            increment: inc,
            dirs: &d,
            max_range: 8.0,
        };
        let targets = [
            Target {
                shape: Shape2::Circle {
                    center: [-2.0, 0.1],
                    radius: 0.07,
                },
                label: BeamLabel::Leg { person: 1, leg: 0 },
            },
            Target {
                shape: Shape2::Segment {
                    a: [-5.0, -3.0],
                    b: [-5.0, 3.0],
                },
                label: BeamLabel::Wall,
            },
            Target {
                shape: Shape2::Box {
                    center: [1.0, 2.0],
                    half: [0.4, 0.2],
                    yaw: 0.3,
                },
                label: BeamLabel::Static(2),
            },
            Target {
                shape: Shape2::Circle {
                    center: [3.0, 0.0],
                    radius: 0.3,
                },
                label: BeamLabel::Static(3),
            },
        ];
        let mut fast = Vec::new();
        cast(&beams, &targets, &mut fast);
        for (i, dir) in d.iter().enumerate() {
            let mut best: Option<(f64, BeamLabel)> = None;
            for t in &targets {
                if let Some(r) = t.shape.ray(beams.origin, *dir, 8.0)
                    && best.is_none_or(|b| r < b.0)
                {
                    best = Some((r, t.label));
                }
            }
            assert_eq!(fast[i], best, "beam {i}");
        }
        assert!(
            fast.iter()
                .flatten()
                .any(|h| h.1 == BeamLabel::Leg { person: 1, leg: 0 })
        );
        assert!(fast.iter().flatten().any(|h| h.1 == BeamLabel::Static(2)));
    }

    /// Over a plan of hundreds of targets the grid-culled scan is the scan of all targets,
    /// beam for beam, wherever the laser stands.
    #[test]
    fn grid_culling_equals_casting_everything() {
        let mut targets = Vec::new();
        for i in 0..40 {
            for j in 0..30 {
                let c = [i as f64 * 1.5 + 0.3 * (j % 3) as f64, j as f64 * 2.0];
                let shape = if (i + j) % 3 == 0 {
                    Shape2::Box {
                        center: c,
                        half: [0.3, 0.1],
                        yaw: 0.1 * i as f64,
                    }
                } else {
                    Shape2::Circle {
                        center: c,
                        radius: 0.05 + 0.01 * (j % 5) as f64,
                    }
                };
                targets.push(Target {
                    shape,
                    label: BeamLabel::Static((i * 30 + j) as u32),
                });
            }
        }
        // Long walls across the whole plan.
        for y in [-1.0, 61.0] {
            targets.push(Target {
                shape: Shape2::Segment {
                    a: [-1.0, y],
                    b: [61.0, y],
                },
                label: BeamLabel::Wall,
            });
        }
        let index = StaticTargets::new(targets.clone());
        assert!(index.grid.is_some());
        let inc = 0.5f64.to_radians();
        for (k, origin) in [[0.7, 0.9], [30.1, 31.3], [58.9, 1.1], [10.0, 60.2]]
            .into_iter()
            .enumerate()
        {
            let first = -2.0 + k as f64;
            let d = dirs(first, inc, 721);
            let beams = Beams {
                origin,
                first,
                increment: inc,
                dirs: &d,
                max_range: 8.0,
            };
            let (mut all, mut culled, mut scratch) = (Vec::new(), Vec::new(), Vec::new());
            cast(&beams, &targets, &mut all);
            let near: Vec<&Target> = index.near(origin, 8.0, &mut scratch).collect();
            assert!(
                near.len() < targets.len() / 4,
                "{} of {}",
                near.len(),
                targets.len()
            );
            cast(&beams, near, &mut culled);
            assert_eq!(all, culled, "at {origin:?}");
            assert!(all.iter().flatten().count() > 300);
        }
    }

    use proptest::prelude::*;

    fn shape() -> impl Strategy<Value = Shape2> {
        let c = (-6.0f64..6.0, -6.0f64..6.0);
        prop_oneof![
            (c.clone(), 0.01f64..0.5).prop_map(|((x, y), radius)| Shape2::Circle {
                center: [x, y],
                radius
            }),
            (c.clone(), 0.02f64..1.0, 0.02f64..1.0, -3.2f64..3.2).prop_map(
                |((x, y), hx, hy, yaw)| Shape2::Box {
                    center: [x, y],
                    half: [hx, hy],
                    yaw
                }
            ),
            (c.clone(), c).prop_map(|((ax, ay), (bx, by))| Shape2::Segment {
                a: [ax, ay],
                b: [bx, by]
            }),
        ]
    }

    proptest! {
        /// Culling by angular span never drops a beam that brute force would hit.
        #[test]
        fn culling_never_changes_a_scan(
            shapes in proptest::collection::vec(shape(), 1..12),
            origin in (-3.0f64..3.0, -3.0f64..3.0),
            first in -7.0f64..7.0,
            res_deg in 0.25f64..2.0,
            fov_deg in 10.0f64..360.0,
        ) {
            let inc = res_deg.to_radians();
            let n = (fov_deg / res_deg) as usize + 1;
            let d = dirs(first, inc, n);
            let origin = [origin.0, origin.1];
            let beams = Beams { origin, first, increment: inc, dirs: &d, max_range: 8.0 };
            let targets: Vec<Target> = shapes
                .iter()
                .enumerate()
                .map(|(i, s)| Target { shape: *s, label: BeamLabel::Static(i as u32) })
                .collect();
            let mut fast = Vec::new();
            cast(&beams, &targets, &mut fast);
            for (i, dir) in d.iter().enumerate() {
                let mut best: Option<(f64, BeamLabel)> = None;
                for t in &targets {
                    if let Some(r) = t.shape.ray(origin, *dir, 8.0)
                        && best.is_none_or(|b| r < b.0)
                    {
                        best = Some((r, t.label));
                    }
                }
                prop_assert_eq!(fast[i], best, "beam {}", i);
            }
        }

        /// A ray's hit point lies on the shape's boundary.
        #[test]
        fn hits_lie_on_the_boundary(s in shape(), origin in (-8.0f64..8.0, -8.0f64..8.0), a in -3.2f64..3.2) {
            let o = [origin.0, origin.1];
            let dir = [a.cos(), a.sin()];
            if s.distance(o).0 > 1e-9
                && let Some(t) = s.ray(o, dir, 100.0)
            {
                let p = [o[0] + t * dir[0], o[1] + t * dir[1]];
                prop_assert!(s.distance(p).0.abs() < 1e-6, "{:?} at {:?}", s, p);
            }
        }
    }
}
