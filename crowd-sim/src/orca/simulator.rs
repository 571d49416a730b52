//! The ORCA simulator: agents, obstacles and the step, as RVO2's `RVOSimulator`. Each step
//! rebuilds the agent kd-tree, computes every agent's new velocity in parallel (rayon) from
//! the same read-only state, then moves every agent.

use rayon::prelude::*;

use super::agent::{AgentParams, Scratch, World, compute_new_velocity};
use super::kdtree::{AgentTree, ObstacleTree};
use super::obstacle::{ObstacleVertex, add_polygon};
use super::vector::Vec2;

/// An ORCA crowd: per-agent state in flat arrays.
pub struct Simulator {
    time_step: f32,
    defaults: AgentParams,
    positions: Vec<Vec2>,
    velocities: Vec<Vec2>,
    pref_velocities: Vec<Vec2>,
    new_velocities: Vec<Vec2>,
    params: Vec<AgentParams>,
    obstacles: Vec<ObstacleVertex>,
    agent_tree: AgentTree,
    obstacle_tree: ObstacleTree,
    scratch: Vec<Scratch>,
    global_time: f32,
    /// Whether positions changed since the agent tree was built.
    tree_dirty: bool,
}

impl Simulator {
    /// A simulator with time step `time_step` and the parameters new agents get.
    pub fn new(time_step: f32, defaults: AgentParams) -> Simulator {
        Simulator {
            time_step,
            defaults,
            positions: Vec::new(),
            velocities: Vec::new(),
            pref_velocities: Vec::new(),
            new_velocities: Vec::new(),
            params: Vec::new(),
            obstacles: Vec::new(),
            agent_tree: AgentTree::default(),
            obstacle_tree: ObstacleTree::default(),
            scratch: Vec::new(),
            global_time: 0.0,
            tree_dirty: true,
        }
    }

    /// Adds an agent with the default parameters at rest; returns its index.
    pub fn add_agent(&mut self, position: Vec2) -> usize {
        self.add_agent_with(position, self.defaults, Vec2::ZERO)
    }

    /// Adds an agent with its own parameters and initial velocity.
    pub fn add_agent_with(&mut self, position: Vec2, params: AgentParams, velocity: Vec2) -> usize {
        self.positions.push(position);
        self.velocities.push(velocity);
        self.pref_velocities.push(Vec2::ZERO);
        self.new_velocities.push(Vec2::ZERO);
        self.params.push(params);
        self.tree_dirty = true;
        self.positions.len() - 1
    }

    /// Adds a polygonal obstacle (vertices counter-clockwise); call [`Self::process_obstacles`]
    /// after the last one. Returns the first vertex's index, `None` with under two vertices.
    pub fn add_obstacle(&mut self, vertices: &[Vec2]) -> Option<usize> {
        add_polygon(&mut self.obstacles, vertices)
    }

    /// Builds the obstacle kd-tree (splitting edges as RVO2 does).
    pub fn process_obstacles(&mut self) {
        self.obstacle_tree = ObstacleTree::build(&mut self.obstacles);
    }

    pub fn num_agents(&self) -> usize {
        self.positions.len()
    }

    pub fn time_step(&self) -> f32 {
        self.time_step
    }

    pub fn global_time(&self) -> f32 {
        self.global_time
    }

    pub fn position(&self, agent: usize) -> Vec2 {
        self.positions[agent]
    }

    pub fn positions(&self) -> &[Vec2] {
        &self.positions
    }

    pub fn velocity(&self, agent: usize) -> Vec2 {
        self.velocities[agent]
    }

    pub fn set_position(&mut self, agent: usize, p: Vec2) {
        self.positions[agent] = p;
        self.tree_dirty = true;
    }

    /// Removes every agent (obstacles stay).
    pub fn clear_agents(&mut self) {
        self.positions.clear();
        self.velocities.clear();
        self.pref_velocities.clear();
        self.new_velocities.clear();
        self.params.clear();
        self.agent_tree = AgentTree::default();
        self.tree_dirty = true;
    }

    pub fn set_velocity(&mut self, agent: usize, v: Vec2) {
        self.velocities[agent] = v;
    }

    pub fn set_pref_velocity(&mut self, agent: usize, v: Vec2) {
        self.pref_velocities[agent] = v;
    }

    pub fn params_mut(&mut self, agent: usize) -> &mut AgentParams {
        &mut self.params[agent]
    }

    /// The velocities every agent would take this step, without moving anyone (what the
    /// sampler needs: one ORCA step from the current state for a set of desired velocities).
    pub fn compute_velocities(&mut self) -> &[Vec2] {
        if self.tree_dirty {
            self.agent_tree.build(&self.positions);
            self.tree_dirty = false;
        }
        let world = World {
            positions: &self.positions,
            velocities: &self.velocities,
            params: &self.params,
            obstacles: &self.obstacles,
            agent_tree: &self.agent_tree,
            obstacle_tree: &self.obstacle_tree,
            time_step: self.time_step,
        };
        let prefs = &self.pref_velocities;
        // Several chunks per thread: a worker that is still waking up steals the later chunks
        // instead of leaving the whole second half to the calling thread. Sequential for one
        // thread or a small crowd.
        let threads = rayon::current_num_threads().max(1);
        let n = self.positions.len();
        let chunks = if threads == 1 || n < 128 {
            1
        } else {
            (threads * 8).min(n.div_ceil(32))
        };
        if self.scratch.len() < chunks {
            self.scratch.resize_with(chunks, Scratch::default);
        }
        let chunk = n.div_ceil(chunks).max(1);
        if chunks == 1 {
            let scratch = &mut self.scratch[0];
            for (i, v) in self.new_velocities.iter_mut().enumerate() {
                *v = compute_new_velocity(&world, i, prefs[i], scratch);
            }
            return &self.new_velocities;
        }
        self.new_velocities
            .par_chunks_mut(chunk)
            .zip(self.scratch.par_iter_mut())
            .enumerate()
            .for_each(|(c, (out, scratch))| {
                for (k, v) in out.iter_mut().enumerate() {
                    let i = c * chunk + k;
                    *v = compute_new_velocity(&world, i, prefs[i], scratch);
                }
            });
        &self.new_velocities
    }

    /// One simulation step: new velocities for everyone, then every agent moves.
    pub fn step(&mut self) {
        self.tree_dirty = true; // RVO2 rebuilds the tree every step
        self.compute_velocities();
        self.tree_dirty = true;
        let dt = self.time_step;
        for ((p, v), nv) in self
            .positions
            .iter_mut()
            .zip(&mut self.velocities)
            .zip(&self.new_velocities)
        {
            *v = *nv;
            *p = *p + *v * dt;
        }
        self.global_time += self.time_step;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> AgentParams {
        AgentParams {
            neighbor_dist: 15.0,
            max_neighbors: 10,
            time_horizon: 10.0,
            time_horizon_obst: 10.0,
            radius: 0.5,
            max_speed: 1.5,
        }
    }

    #[test]
    fn two_agents_head_on_pass_each_other_without_touching() {
        let mut sim = Simulator::new(0.1, params());
        // A centimetre of asymmetry: perfectly symmetric head-on agents stop face to face in
        // ORCA (RVO2's examples perturb preferred velocities for the same reason).
        let a = sim.add_agent(Vec2::new(-5.0, 0.01));
        let b = sim.add_agent(Vec2::new(5.0, 0.0));
        let mut closest = f32::INFINITY;
        for _ in 0..200 {
            sim.set_pref_velocity(a, Vec2::new(1.0, 0.0));
            sim.set_pref_velocity(b, Vec2::new(-1.0, 0.0));
            sim.step();
            closest = closest.min((sim.position(a) - sim.position(b)).abs());
        }
        assert!(closest >= 1.0 - 1e-3, "agents came within {closest} m (radii sum 1 m)");
        // Both got past each other and kept going.
        assert!(
            sim.position(a).x > 5.0 && sim.position(b).x < -5.0,
            "{:?} {:?}",
            sim.position(a),
            sim.position(b)
        );
    }

    #[test]
    fn an_agent_skirts_an_obstacle_without_entering_it() {
        // The straight path passes 0.2 m above the box, closer than the agent's radius.
        let mut sim = Simulator::new(0.1, params());
        let a = sim.add_agent(Vec2::new(-5.0, 1.2));
        sim.add_obstacle(&[
            Vec2::new(-1.0, -1.0),
            Vec2::new(1.0, -1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(-1.0, 1.0),
        ]);
        sim.process_obstacles();
        for _ in 0..200 {
            let to_goal = Vec2::new(5.0, 1.2) - sim.position(a);
            sim.set_pref_velocity(
                a,
                if to_goal.abs_sq() > 1.0 {
                    to_goal.normalize()
                } else {
                    to_goal
                },
            );
            sim.step();
            let p = sim.position(a);
            let clearance = (p.x.abs() - 1.0).max(0.0).hypot((p.y.abs() - 1.0).max(0.0));
            assert!(
                clearance >= 0.5 - 1e-3,
                "{clearance} m from the box at {p:?} (radius 0.5)"
            );
        }
        assert!(
            (sim.position(a) - Vec2::new(5.0, 1.2)).abs() < 0.5,
            "{:?}",
            sim.position(a)
        );
    }
}
