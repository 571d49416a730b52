//! One agent's ORCA step: its neighbours, the ORCA half-planes from obstacles and agents, and
//! the new velocity from the linear programs. Mirrors RVO2's `Agent::computeNeighbors` and
//! `Agent::computeNewVelocity`.

use super::kdtree::{AgentTree, ObstacleTree};
use super::linear_program::{Line, RVO_EPSILON, linear_program2, linear_program3};
use super::obstacle::ObstacleVertex;
use super::vector::{Vec2, det, dist_sq_point_segment};

/// RVO2's per-agent parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentParams {
    /// Neighbours farther than this (centre to centre) are ignored.
    pub neighbor_dist: f32,
    /// At most this many nearest neighbours are considered.
    pub max_neighbors: usize,
    /// How far ahead (time) collisions with other agents are avoided.
    pub time_horizon: f32,
    /// How far ahead (time) collisions with obstacles are avoided.
    pub time_horizon_obst: f32,
    pub radius: f32,
    pub max_speed: f32,
}

/// Read-only state of the whole crowd during one step.
pub struct World<'a> {
    pub positions: &'a [Vec2],
    pub velocities: &'a [Vec2],
    pub params: &'a [AgentParams],
    pub obstacles: &'a [ObstacleVertex],
    pub agent_tree: &'a AgentTree,
    pub obstacle_tree: &'a ObstacleTree,
    pub time_step: f32,
}

/// Per-thread scratch buffers, reused across agents and steps (no allocation per step once warm).
#[derive(Default)]
pub struct Scratch {
    agent_neighbors: Vec<(f32, usize)>,
    obstacle_neighbors: Vec<(f32, usize)>,
    lines: Vec<Line>,
    proj_lines: Vec<Line>,
}

/// The new velocity of agent `me` given its preferred velocity: the velocity nearest it that
/// stays out of every neighbour's velocity obstacle (Eq. 7) over the time horizon, found by
/// linear programming over the ORCA half-planes.
pub fn compute_new_velocity(world: &World, me: usize, pref_velocity: Vec2, s: &mut Scratch) -> Vec2 {
    compute_neighbors(world, me, s);
    let p = world.params[me];
    let position = world.positions[me];
    let velocity = world.velocities[me];
    s.lines.clear();
    obstacle_lines(world, me, s);
    let num_obst_lines = s.lines.len();

    // One ORCA half-plane per neighbour B, from the velocity obstacle of Eq. 7 of the seed paper,
    // VO_A|B^T = { v | exists t in [0, T]: v t in D(p_B - p_A, r_A + r_B) }: a cone truncated by
    // the disc at (p_B - p_A) / T. u is the smallest change of the relative velocity that leaves
    // it (to the cut-off circle or to a leg of the cone); A takes half of it, along `direction`.
    let inv_time_horizon = 1.0 / p.time_horizon;
    for &(_, other) in &s.agent_neighbors {
        let relative_position = world.positions[other] - position;
        let relative_velocity = velocity - world.velocities[other];
        let dist_sq = relative_position.abs_sq();
        let combined_radius = p.radius + world.params[other].radius;
        let combined_radius_sq = combined_radius * combined_radius;
        let direction;
        let u;
        if dist_sq > combined_radius_sq {
            // No collision.
            let w = relative_velocity - inv_time_horizon * relative_position;
            let w_length_sq = w.abs_sq();
            let dot_product1 = w.dot(relative_position);
            if dot_product1 < 0.0 && dot_product1 * dot_product1 > combined_radius_sq * w_length_sq {
                // Project on the cut-off circle.
                let w_length = w_length_sq.sqrt();
                let unit_w = w / w_length;
                direction = Vec2::new(unit_w.y, -unit_w.x);
                u = (combined_radius * inv_time_horizon - w_length) * unit_w;
            } else {
                // Project on the legs.
                direction = if det(relative_position, w) > 0.0 {
                    left_leg_dir(relative_position, dist_sq, combined_radius)
                } else {
                    -right_leg_dir(relative_position, dist_sq, combined_radius)
                };
                let dot_product2 = relative_velocity.dot(direction);
                u = dot_product2 * direction - relative_velocity;
            }
        } else {
            // Collision: project on the cut-off circle of time step.
            let inv_time_step = 1.0 / world.time_step;
            let w = relative_velocity - inv_time_step * relative_position;
            let w_length = w.abs();
            let unit_w = w / w_length;
            direction = Vec2::new(unit_w.y, -unit_w.x);
            u = (combined_radius * inv_time_step - w_length) * unit_w;
        }
        s.lines.push(Line {
            point: velocity + 0.5 * u,
            direction,
        });
    }

    let mut new_velocity = Vec2::ZERO;
    let line_fail = linear_program2(&s.lines, p.max_speed, pref_velocity, false, &mut new_velocity);
    if line_fail < s.lines.len() {
        linear_program3(
            &s.lines,
            num_obst_lines,
            line_fail,
            p.max_speed,
            &mut new_velocity,
            &mut s.proj_lines,
        );
    }
    new_velocity
}

/// Direction of the left tangent from the origin to the disc of `radius` at `p`
/// (`dist_sq = |p|^2`), as RVO2 writes it.
#[inline]
fn left_leg_dir(p: Vec2, dist_sq: f32, radius: f32) -> Vec2 {
    let leg = (dist_sq - radius * radius).sqrt();
    Vec2::new(p.x * leg - p.y * radius, p.x * radius + p.y * leg) / dist_sq
}

/// Direction of the right tangent (see [`left_leg_dir`]).
#[inline]
fn right_leg_dir(p: Vec2, dist_sq: f32, radius: f32) -> Vec2 {
    let leg = (dist_sq - radius * radius).sqrt();
    Vec2::new(p.x * leg + p.y * radius, -p.x * radius + p.y * leg) / dist_sq
}

fn compute_neighbors(world: &World, me: usize, s: &mut Scratch) {
    let p = world.params[me];
    let position = world.positions[me];
    s.obstacle_neighbors.clear();
    let range = p.time_horizon_obst * p.max_speed + p.radius;
    let obstacle_range_sq = range * range;
    let neighbors = &mut s.obstacle_neighbors;
    world
        .obstacle_tree
        .query(world.obstacles, position, obstacle_range_sq, &mut |o| {
            let next = world.obstacles[o].next;
            let dist_sq = dist_sq_point_segment(world.obstacles[o].point, world.obstacles[next].point, position);
            if dist_sq < obstacle_range_sq {
                insert_sorted(neighbors, (dist_sq, o), usize::MAX);
            }
        });
    s.agent_neighbors.clear();
    if p.max_neighbors > 0 {
        let mut range_sq = p.neighbor_dist * p.neighbor_dist;
        let neighbors = &mut s.agent_neighbors;
        world.agent_tree.query(position, &mut range_sq, &mut |other, range_sq| {
            if other == me {
                return;
            }
            let dist_sq = (position - world.positions[other]).abs_sq();
            if dist_sq < *range_sq {
                insert_sorted(neighbors, (dist_sq, other), p.max_neighbors);
                if neighbors.len() == p.max_neighbors {
                    *range_sq = neighbors.last().unwrap().0;
                }
            }
        });
    }
}

/// RVO2's insertion: append (or overwrite the last when full), then bubble towards the front
/// past strictly larger distances.
fn insert_sorted(list: &mut Vec<(f32, usize)>, item: (f32, usize), cap: usize) {
    if list.len() < cap {
        list.push(item);
    }
    let mut i = list.len() - 1;
    while i != 0 && item.0 < list[i - 1].0 {
        list[i] = list[i - 1];
        i -= 1;
    }
    list[i] = item;
}

fn obstacle_lines(world: &World, me: usize, s: &mut Scratch) {
    let obs = world.obstacles;
    let p = world.params[me];
    let (position, velocity, radius) = (world.positions[me], world.velocities[me], p.radius);
    let inv_time_horizon_obst = 1.0 / p.time_horizon_obst;
    for &(_, first) in &s.obstacle_neighbors {
        let mut o1 = first;
        let mut o2 = obs[o1].next;
        let relative_position1 = obs[o1].point - position;
        let relative_position2 = obs[o2].point - position;
        // Already covered by earlier obstacle lines?
        let covered = s.lines.iter().any(|l| {
            det(inv_time_horizon_obst * relative_position1 - l.point, l.direction) - inv_time_horizon_obst * radius
                >= -RVO_EPSILON
                && det(inv_time_horizon_obst * relative_position2 - l.point, l.direction)
                    - inv_time_horizon_obst * radius
                    >= -RVO_EPSILON
        });
        if covered {
            continue;
        }
        let dist_sq1 = relative_position1.abs_sq();
        let dist_sq2 = relative_position2.abs_sq();
        let radius_sq = radius * radius;
        let obstacle_vector = obs[o2].point - obs[o1].point;
        let s_ = (-relative_position1).dot(obstacle_vector) / obstacle_vector.abs_sq();
        let dist_sq_line = (-relative_position1 - s_ * obstacle_vector).abs_sq();
        if s_ < 0.0 && dist_sq1 <= radius_sq {
            // Collision with the left vertex; ignored if non-convex.
            if obs[o1].convex {
                s.lines.push(Line {
                    point: Vec2::ZERO,
                    direction: Vec2::new(-relative_position1.y, relative_position1.x).normalize(),
                });
            }
            continue;
        } else if s_ > 1.0 && dist_sq2 <= radius_sq {
            // Collision with the right vertex; ignored if non-convex or handled by the next edge.
            if obs[o2].convex && det(relative_position2, obs[o2].unit_dir) >= 0.0 {
                s.lines.push(Line {
                    point: Vec2::ZERO,
                    direction: Vec2::new(-relative_position2.y, relative_position2.x).normalize(),
                });
            }
            continue;
        } else if (0.0..1.0).contains(&s_) && dist_sq_line <= radius_sq {
            // Collision with the edge.
            s.lines.push(Line {
                point: Vec2::ZERO,
                direction: -obs[o1].unit_dir,
            });
            continue;
        }
        // No collision: compute the legs. Seen obliquely, both legs can come from one vertex;
        // at a non-convex vertex a leg extends the cut-off line.
        let (mut left_leg, mut right_leg);
        if s_ < 0.0 && dist_sq_line <= radius_sq {
            // The left vertex defines the velocity obstacle.
            if !obs[o1].convex {
                continue;
            }
            o2 = o1;
            left_leg = left_leg_dir(relative_position1, dist_sq1, radius);
            right_leg = right_leg_dir(relative_position1, dist_sq1, radius);
        } else if s_ > 1.0 && dist_sq_line <= radius_sq {
            // The right vertex defines the velocity obstacle.
            if !obs[o2].convex {
                continue;
            }
            o1 = o2;
            left_leg = left_leg_dir(relative_position2, dist_sq2, radius);
            right_leg = right_leg_dir(relative_position2, dist_sq2, radius);
        } else {
            // The usual situation.
            left_leg = if obs[o1].convex {
                left_leg_dir(relative_position1, dist_sq1, radius)
            } else {
                -obs[o1].unit_dir
            };
            right_leg = if obs[o2].convex {
                right_leg_dir(relative_position2, dist_sq2, radius)
            } else {
                obs[o1].unit_dir
            };
        }
        // A leg may not point into the neighbouring edge at a convex vertex; then the edge's
        // cut-off line is used, and velocities projected on that "foreign" leg add no line.
        let left_neighbor = obs[o1].prev;
        let (mut left_foreign, mut right_foreign) = (false, false);
        if obs[o1].convex && det(left_leg, -obs[left_neighbor].unit_dir) >= 0.0 {
            left_leg = -obs[left_neighbor].unit_dir;
            left_foreign = true;
        }
        if obs[o2].convex && det(right_leg, obs[o2].unit_dir) <= 0.0 {
            right_leg = obs[o2].unit_dir;
            right_foreign = true;
        }
        // Cut-off centres.
        let left_cutoff = inv_time_horizon_obst * (obs[o1].point - position);
        let right_cutoff = inv_time_horizon_obst * (obs[o2].point - position);
        let cutoff_vec = right_cutoff - left_cutoff;
        let same = o1 == o2;
        let t = if same {
            0.5
        } else {
            (velocity - left_cutoff).dot(cutoff_vec) / cutoff_vec.abs_sq()
        };
        let t_left = (velocity - left_cutoff).dot(left_leg);
        let t_right = (velocity - right_cutoff).dot(right_leg);
        if (t < 0.0 && t_left < 0.0) || (same && t_left < 0.0 && t_right < 0.0) {
            // Project on the left cut-off circle.
            let unit_w = (velocity - left_cutoff).normalize();
            s.lines.push(Line {
                point: left_cutoff + radius * inv_time_horizon_obst * unit_w,
                direction: Vec2::new(unit_w.y, -unit_w.x),
            });
            continue;
        } else if t > 1.0 && t_right < 0.0 {
            // Project on the right cut-off circle.
            let unit_w = (velocity - right_cutoff).normalize();
            s.lines.push(Line {
                point: right_cutoff + radius * inv_time_horizon_obst * unit_w,
                direction: Vec2::new(unit_w.y, -unit_w.x),
            });
            continue;
        }
        // Project on the left leg, the right leg or the cut-off line, whichever is closest.
        // (Written as RVO2 writes it: a NaN t must not select the infinite branch.)
        #[allow(clippy::manual_range_contains)]
        let dist_sq_cutoff = if t < 0.0 || t > 1.0 || same {
            f32::INFINITY
        } else {
            (velocity - (left_cutoff + t * cutoff_vec)).abs_sq()
        };
        let dist_sq_left = if t_left < 0.0 {
            f32::INFINITY
        } else {
            (velocity - (left_cutoff + t_left * left_leg)).abs_sq()
        };
        let dist_sq_right = if t_right < 0.0 {
            f32::INFINITY
        } else {
            (velocity - (right_cutoff + t_right * right_leg)).abs_sq()
        };
        let line = if dist_sq_cutoff <= dist_sq_left && dist_sq_cutoff <= dist_sq_right {
            let direction = -obs[o1].unit_dir;
            Line {
                point: left_cutoff + radius * inv_time_horizon_obst * Vec2::new(-direction.y, direction.x),
                direction,
            }
        } else if dist_sq_left <= dist_sq_right {
            if left_foreign {
                continue;
            }
            Line {
                point: left_cutoff + radius * inv_time_horizon_obst * Vec2::new(-left_leg.y, left_leg.x),
                direction: left_leg,
            }
        } else {
            if right_foreign {
                continue;
            }
            let direction = -right_leg;
            Line {
                point: right_cutoff + radius * inv_time_horizon_obst * Vec2::new(-direction.y, direction.x),
                direction,
            }
        };
        s.lines.push(line);
    }
}
