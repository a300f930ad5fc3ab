//! People in a floor plan: `[crowd] people` walkers live in the walkable region connected to
//! the robot's start (nobody enters or leaves); each group walks from place to place along
//! the shortest path ([`crate::walk`]), and on arriving draws its next goal.

use std::sync::Arc;

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::{Crowd, Group, NewPerson, Pending, formation};
use crate::geom::{add, norm, rotate, sub};
use crate::walk::Walk;
use crate::world::{BODY_RADIUS, World};

/// A group at its last waypoint within this distance starts its next trip, metres.
const ARRIVED_M: f64 = 0.8;
/// Standing people keep this far from the robot's route, metres.
const ROUTE_CLEAR_M: f64 = 1.0;

/// Gives `group` (centroid `c`) its next trip when it has arrived at its goal.
pub(super) fn next_trip(group: &mut Group, c: [f64; 2], walk: &Walk, rng: &mut ChaCha8Rng) {
    let at_end = group.wp + 1 >= group.waypoints.len()
        && group
            .waypoints
            .last()
            .is_none_or(|w| norm(sub(c, *w)) < ARRIVED_M);
    if !at_end {
        return;
    }
    for _ in 0..4 {
        let k = walk.draw_goal(c, rng);
        let path = walk.path(c, k);
        if !path.is_empty() {
            group.waypoints = path;
            group.wp = 0;
            return;
        }
    }
}

impl Crowd {
    /// Makes this a crowd of a floor plan with the walkable region `walk`.
    pub(crate) fn set_walk(&mut self, walk: Arc<Walk>) {
        self.walk = Some(walk);
    }

    /// Whether a body at `p` stands in the region, clear of the robot and of people.
    fn free_in_plan(&self, walk: &Walk, robot: [f64; 2], p: [f64; 2]) -> bool {
        walk.walkable(p)
            && norm(sub(p, robot)) >= 1.2
            && self
                .people
                .iter()
                .all(|q| norm(sub(q.pos, p)) > 2.0 * BODY_RADIUS + 0.15)
    }

    /// Fills the plan at time 0: walking groups at random places of the region, each on its
    /// way to a goal, and the standing people off the robot's route.
    pub(super) fn populate_plan(&mut self, robot: [f64; 2], world: &mut World) {
        let Some(walk) = self.walk.clone() else {
            return;
        };
        let target = self.cfg.people as usize;
        let density = self.cfg.people as f64 / walk.area().max(1.0);
        let mut attempts = 0;
        while self.walkers() < target && attempts < 400 {
            attempts += 1;
            let room = target - self.walkers();
            let size = self
                .rng
                .random_range(1..=(self.cfg.max_group_size as usize).min(room).max(1));
            let speed = self.draw_speed();
            let anchor = walk.random_point(&mut self.rng);
            let goal = walk.draw_goal(anchor, &mut self.rng);
            let path = walk.path(anchor, goal);
            let Some(first) = path.first() else {
                continue;
            };
            let d = sub(*first, anchor);
            let angle = if norm(d) > 1e-9 {
                d[1].atan2(d[0])
            } else {
                0.0
            };
            let slots = formation(size, density);
            let members: Vec<[f64; 2]> = slots
                .iter()
                .map(|s| add(anchor, rotate(*s, angle)))
                .collect();
            if !members.iter().all(|m| self.free_in_plan(&walk, robot, *m)) {
                continue;
            }
            let spec = Pending {
                size,
                dir: 0.0,
                speed,
                lane_in: 0.0,
                lane_out: 0.0,
                mid: anchor,
            };
            self.add_group(
                spec,
                &slots,
                &members,
                [angle.cos(), angle.sin()],
                path,
                true,
                world,
            );
        }
        for _ in 0..self.cfg.standing {
            for _attempt in 0..200 {
                let p = walk.random_point(&mut self.rng);
                let yaw = self
                    .rng
                    .random_range(-std::f64::consts::PI..std::f64::consts::PI);
                if walk.route_distance(p) > ROUTE_CLEAR_M && self.free_in_plan(&walk, robot, p) {
                    let g = self.next_group;
                    self.next_group += 1;
                    let n = NewPerson {
                        group: g,
                        pos: p,
                        heading: rotate([1.0, 0.0], yaw),
                        standing: true,
                        speed: 0.0,
                        slot: [0.0, 0.0],
                        traits: None,
                    };
                    self.new_person(n, world);
                    break;
                }
            }
        }
    }
}
