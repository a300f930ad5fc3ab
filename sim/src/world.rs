//! The one boundary with rapier2d: every rapier and glam type stays in this module; the rest
//! of the crate speaks `[f64; 2]` and [`Pose2`].
//!
//! Collision groups: group 1 is the physical layer (torsos, the robot, walls and clutter
//! footprints push each other); group `k + 2` is the scan plane of rig laser `k`. A laser's
//! rays use the filter `(layer k, layer k)` and exclude the robot's body, so they see walls
//! and the parts of clutter cut by their plane, and never the torsos. People's legs are not in
//! the rapier world: they would move every frame for a caster the simulation does not use;
//! rapier's ray cast meets their cross-sections at the laser's height as parry2d shapes, cast
//! one by one ([`World::cast_rays`]).

use qftr_core::scan::Pose2;
use rapier2d::math::{Pose, Vector};
use rapier2d::prelude::*;

use crate::caster::Target;
use crate::frame::BeamLabel;
use crate::geom::Shape2;
use crate::scene::Scene;

const PHYS: Group = Group::GROUP_1;

fn layer(k: usize) -> Group {
    Group::from_bits_truncate(1u32 << (k + 1))
}

fn v(p: [f64; 2]) -> Vector {
    Vector::new(p[0] as f32, p[1] as f32)
}

fn groups(g: Group) -> InteractionGroups {
    InteractionGroups::new(g, g, InteractionTestMode::And)
}

// Labels in collider user data: kind << 64 | a << 32 (a: the object's or person's id).
const KIND_WALL: u128 = 1;
const KIND_STATIC: u128 = 2;
const KIND_ROBOT: u128 = 4;
const KIND_BODY: u128 = 5;

fn label_data(kind: u128, a: u32) -> u128 {
    kind << 64 | u128::from(a) << 32
}

fn decode_label(data: u128) -> BeamLabel {
    let kind = data >> 64;
    let a = (data >> 32) as u32;
    match kind {
        KIND_WALL => BeamLabel::Wall,
        KIND_STATIC => BeamLabel::Static(a),
        // Never in a laser layer's query result (the robot is excluded, bodies are not in
        // any layer); mapped to Nothing rather than panicking.
        _ => BeamLabel::Nothing,
    }
}

fn collider_for(shape: &Shape2) -> ColliderBuilder {
    match *shape {
        Shape2::Circle { center, radius } => {
            ColliderBuilder::ball(radius as f32).translation(v(center))
        }
        Shape2::Box { center, half, yaw } => {
            ColliderBuilder::cuboid(half[0] as f32, half[1] as f32)
                .translation(v(center))
                .rotation(yaw as f32)
        }
        Shape2::Segment { a, b } => ColliderBuilder::segment(v(a), v(b)),
    }
}

/// A person's rapier handle: the torso body.
#[derive(Clone, Debug)]
pub(crate) struct PersonHandles {
    body: RigidBodyHandle,
}

/// The rapier world of a simulation.
pub(crate) struct World {
    pw: PhysicsWorld,
    robot: RigidBodyHandle,
}

/// Torso disc radius, metres (pedsim's body radius).
pub(crate) const BODY_RADIUS: f64 = 0.2;
/// Robot footprint half extents, metres.
pub(crate) const ROBOT_HALF: [f64; 2] = [0.3, 0.25];

impl World {
    /// Builds walls, clutter and the robot; `heights` are the rig lasers' scan heights. The
    /// first `map_faces` walls (a map's, thousands of short faces) are one polyline collider,
    /// so that the broad phase sees one static wall, not thousands.
    pub(crate) fn new(
        dt: f64,
        scene: &Scene,
        heights: &[f64],
        robot: Pose2,
        map_faces: usize,
    ) -> Self {
        let mut pw = PhysicsWorld::new();
        pw.gravity = Vector::ZERO;
        // No incremental re-optimisation of the broad phase's tree: it re-balanced the tree
        // every step for the few dozen moving leaves of a scene of static ones (leaving it out
        // takes 8 % off a large map's physics). The tree's shape is only the broad phase's
        // speed: every simulated byte stayed the same (the large map over 600 s, six built-ins).
        pw.broad_phase = BroadPhaseBvh::with_optimization_strategy(BvhOptimizationStrategy::None);
        pw.integration_parameters.dt = dt as f32;
        // People are stiff: contacts between two bodies as firm as against a wall.
        pw.integration_parameters.contact_softness =
            pw.integration_parameters.static_contact_softness;
        let layers = heights.len();
        let all = (0..layers).fold(PHYS, |g, k| g | layer(k));
        let map_faces = map_faces.min(scene.walls.len());
        if map_faces > 0 {
            let faces = &scene.walls[..map_faces];
            let vertices: Vec<Vector> = faces.iter().flat_map(|f| [v(f[0]), v(f[1])]).collect();
            let indices: Vec<[u32; 2]> = (0..faces.len() as u32)
                .map(|k| [2 * k, 2 * k + 1])
                .collect();
            let c = ColliderBuilder::polyline(vertices, Some(indices))
                .collision_groups(groups(all))
                .friction(0.0)
                .user_data(label_data(KIND_WALL, 0));
            pw.insert_collider(c, None);
        }
        for w in &scene.walls[map_faces..] {
            let c = collider_for(&Shape2::Segment { a: w[0], b: w[1] })
                .collision_groups(groups(all))
                .friction(0.0)
                .user_data(label_data(KIND_WALL, 0));
            pw.insert_collider(c, None);
        }
        for o in &scene.objects {
            let foot = collider_for(&o.footprint)
                .collision_groups(groups(PHYS))
                .friction(0.0)
                .user_data(label_data(KIND_STATIC, o.id));
            pw.insert_collider(foot, None);
            for part in &o.parts {
                let g = heights
                    .iter()
                    .enumerate()
                    .filter(|(_, h)| part.visible_at(**h))
                    .fold(Group::NONE, |g, (k, _)| g | layer(k));
                if g.is_empty() {
                    continue;
                }
                let c = collider_for(&part.shape)
                    .collision_groups(groups(g))
                    .user_data(label_data(KIND_STATIC, o.id));
                pw.insert_collider(c, None);
            }
        }
        let body = RigidBodyBuilder::kinematic_position_based()
            .pose(Pose::new(v([robot.x, robot.y]), robot.theta as f32));
        let collider = ColliderBuilder::cuboid(ROBOT_HALF[0] as f32, ROBOT_HALF[1] as f32)
            .collision_groups(groups(all))
            .friction(0.0)
            .user_data(label_data(KIND_ROBOT, 0));
        let (robot, _) = pw.insert(body, collider);
        World { pw, robot }
    }

    /// Adds a person: a torso disc (dynamic, or fixed when standing).
    pub(crate) fn add_person(&mut self, id: u32, pos: [f64; 2], standing: bool) -> PersonHandles {
        let builder = if standing {
            RigidBodyBuilder::fixed()
        } else {
            RigidBodyBuilder::dynamic()
        };
        let body = builder
            .translation(v(pos))
            .lock_rotations()
            .can_sleep(false);
        let collider = ColliderBuilder::ball(BODY_RADIUS as f32)
            .collision_groups(groups(PHYS))
            .friction(0.0)
            .restitution(0.0)
            .density(550.0)
            .user_data(label_data(KIND_BODY, id));
        let (body, _) = self.pw.insert(body, collider);
        PersonHandles { body }
    }

    /// Removes a person's torso.
    pub(crate) fn remove_person(&mut self, h: &PersonHandles) {
        self.pw.remove_body(h.body);
    }

    /// The torso's position and velocity.
    pub(crate) fn body_state(&self, h: &PersonHandles) -> ([f64; 2], [f64; 2]) {
        match self.pw.bodies.get(h.body) {
            Some(b) => {
                let t = b.translation();
                let lv = b.linvel();
                ([t.x as f64, t.y as f64], [lv.x as f64, lv.y as f64])
            }
            None => ([f64::NAN; 2], [0.0; 2]),
        }
    }

    /// Sets the torso's velocity for the next step.
    pub(crate) fn set_body_velocity(&mut self, h: &PersonHandles, vel: [f64; 2]) {
        if let Some(b) = self.pw.bodies.get_mut(h.body) {
            b.set_linvel(v(vel), true);
        }
    }

    /// Where the robot must be after the next step.
    pub(crate) fn set_robot_next(&mut self, p: Pose2) {
        if let Some(b) = self.pw.bodies.get_mut(self.robot) {
            b.set_next_kinematic_position(Pose::new(v([p.x, p.y]), p.theta as f32));
        }
    }

    /// Advances the physics by one step.
    pub(crate) fn step(&mut self) {
        self.pw.step();
    }

    /// Refreshes the broad phase without stepping (after building, so that queries work at
    /// time 0).
    pub(crate) fn refresh(&mut self) {
        self.pw.detect_collisions(&(), &());
    }

    /// rapier's own ray casts for laser layer `k`, excluding the robot, and parry2d's on each
    /// of `movers` (the people's legs this layer cuts): per direction of `dirs`, the distance
    /// to the first hit within `max_range` and its label.
    pub(crate) fn cast_rays(
        &self,
        k: usize,
        origin: [f64; 2],
        dirs: &[[f64; 2]],
        max_range: f64,
        movers: &[Target],
    ) -> Vec<Option<(f64, BeamLabel)>> {
        let filter = QueryFilter::default()
            .groups(groups(layer(k)))
            .exclude_rigid_body(self.robot);
        let qp = self.pw.query_pipeline_with_filter(filter);
        let movers: Vec<(ColliderBuilder, BeamLabel)> = movers
            .iter()
            .map(|m| (collider_for(&m.shape), m.label))
            .collect();
        dirs.iter()
            .map(|dir| {
                let ray = Ray::new(v(origin), v(*dir));
                let mut best = qp.cast_ray(&ray, max_range as f32, true).map(|(h, toi)| {
                    let data = self.pw.colliders.get(h).map(|c| c.user_data).unwrap_or(0);
                    (toi, decode_label(data))
                });
                for (c, label) in &movers {
                    let max = best.map_or(max_range as f32, |b| b.0);
                    if let Some(toi) = c.shape.cast_ray(&c.position, &ray, max, true)
                        && best.is_none_or(|b| toi < b.0)
                    {
                        best = Some((toi, *label));
                    }
                }
                best.map(|(toi, label)| (toi as f64, label))
            })
            .collect()
    }

    /// rapier's ray cast for layer `k` without excluding the robot (for tests: shows that
    /// the exclusion is what keeps the robot's own body out of its scans).
    #[cfg(test)]
    pub(crate) fn cast_ray_including_robot(
        &self,
        k: usize,
        origin: [f64; 2],
        dir: [f64; 2],
        max: f64,
    ) -> Option<(f64, bool)> {
        let filter = QueryFilter::default().groups(groups(layer(k)));
        let qp = self.pw.query_pipeline_with_filter(filter);
        qp.cast_ray(&Ray::new(v(origin), v(dir)), max as f32, true)
            .map(|(h, toi)| {
                let data = self.pw.colliders.get(h).map(|c| c.user_data).unwrap_or(0);
                (toi as f64, data >> 64 == KIND_ROBOT)
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Part, StaticKind, StaticObject};

    #[test]
    fn a_body_driven_into_clutter_or_a_wall_stops_at_its_surface() {
        let pillar = Shape2::Circle {
            center: [5.0, 2.0],
            radius: 0.2,
        };
        let scene = Scene {
            length_m: 10.0,
            width_m: 4.0,
            opening_m: 2.0,
            walls: vec![[[0.0, 0.0], [10.0, 0.0]], [[0.0, 4.0], [10.0, 4.0]]],
            objects: vec![StaticObject {
                id: 0,
                kind: StaticKind::Pillar,
                footprint: pillar,
                parts: vec![Part {
                    shape: pillar,
                    z_min: 0.0,
                    z_max: 3.0,
                }],
            }],
        };
        let mut w = World::new(0.02, &scene, &[0.4], Pose2::new(1.0, 1.0, 0.0), 0);
        let a = w.add_person(0, [3.0, 2.0], false);
        let b = w.add_person(1, [5.0, 1.0], false);
        let (mut min_a, mut min_b) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..150 {
            w.set_body_velocity(&a, [1.6, 0.0]);
            w.set_body_velocity(&b, [0.0, -1.6]);
            w.step();
            let (pa, _) = w.body_state(&a);
            let (pb, _) = w.body_state(&b);
            min_a = min_a.min(pillar.distance(pa).0);
            min_b = min_b.min(pb[1]);
        }
        assert!(min_a > BODY_RADIUS - 0.01, "into the pillar: {min_a}");
        assert!(min_b > BODY_RADIUS - 0.01, "into the wall: {min_b}");
    }
}
