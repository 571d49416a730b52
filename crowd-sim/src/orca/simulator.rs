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

    /// The time step (seconds) of [`Self::step`] and of ORCA's collision case.
    pub fn time_step(&self) -> f32 {
        self.time_step
    }

    /// Changes the time step (seconds).
    pub fn set_time_step(&mut self, time_step: f32) {
        self.time_step = time_step;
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

    /// Moves every agent on by `duration` seconds in [`sub_steps`]`(duration, max_step)` equal
    /// steps, the preferred velocities held; the time step is restored after. Returns the
    /// number of steps.
    pub fn advance(&mut self, duration: f32, max_step: f32) -> usize {
        let steps = sub_steps(duration as f64, max_step as f64);
        let saved = self.time_step;
        self.time_step = duration / steps.max(1) as f32;
        for _ in 0..steps {
            self.step();
        }
        self.time_step = saved;
        steps
    }
}

/// Equal steps of at most `max_step` seconds that cover `duration` seconds: ceil(duration /
/// max_step), none for a duration of zero or less. Durations come from frame numbers over a
/// frame rate, so a ratio within 0.1 % above a whole number counts as that number (k frames with
/// a limit of one frame take k steps, not k + 1).
///
/// # Panics
/// If `max_step` is not positive or `duration` is not finite.
pub fn sub_steps(duration: f64, max_step: f64) -> usize {
    assert!(
        max_step > 0.0 && duration.is_finite(),
        "sub_steps({duration}, {max_step})"
    );
    if duration <= 0.0 {
        return 0;
    }
    ((duration / max_step - 1e-3).ceil() as usize).max(1)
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

    /// Four agents close enough to push one another, heading across each other's paths.
    fn crowd(time_step: f32) -> Simulator {
        let mut sim = Simulator::new(time_step, params());
        for (p, v) in [
            (Vec2::new(-1.0, 0.1), Vec2::new(1.2, 0.0)),
            (Vec2::new(1.0, 0.0), Vec2::new(-1.0, 0.1)),
            (Vec2::new(0.0, -1.2), Vec2::new(0.0, 1.3)),
            (Vec2::new(0.3, 1.5), Vec2::new(0.2, -1.1)),
        ] {
            let i = sim.add_agent_with(p, params(), v);
            sim.set_pref_velocity(i, v * 1.1);
        }
        sim
    }

    #[test]
    fn the_step_for_a_gap_of_k_frames_equals_k_single_steps() {
        for fps in [7.0f32, 7.0 / 3.0] {
            let frame = 1.0 / fps;
            for k in 1..=4usize {
                let mut single = crowd(frame);
                for _ in 0..k {
                    single.step();
                }
                let mut gap = crowd(frame);
                let duration = k as f32 / fps;
                assert_eq!(gap.advance(duration, frame), k, "fps {fps}, k {k}");
                assert_eq!(gap.time_step(), frame);
                for i in 0..single.num_agents() {
                    let (a, b) = (single.position(i), gap.position(i));
                    assert!((a - b).abs() < 1e-5, "fps {fps}, k {k}, agent {i}: {a:?} vs {b:?}");
                    assert!((single.velocity(i) - gap.velocity(i)).abs() < 1e-4);
                }
                // The agents did interact: a free walk would have gone elsewhere.
                let free = Vec2::new(-1.0, 0.1) + Vec2::new(1.32, 0.0) * duration;
                assert!(k == 1 || (single.position(0) - free).abs() > 1e-3);
            }
        }
        // One call over k frames with a limit above the frame is one longer step: it differs.
        let mut one = crowd(1.0 / 7.0);
        assert_eq!(one.advance(3.0 / 7.0, 0.5), 1);
        let mut three = crowd(1.0 / 7.0);
        three.advance(3.0 / 7.0, 1.0 / 7.0);
        assert!((one.position(0) - three.position(0)).abs() > 1e-3);
    }

    #[test]
    fn sub_steps_round_frame_gaps_and_stay_within_the_limit() {
        assert_eq!(sub_steps(1.0 / 7.0, 0.15), 1);
        assert_eq!(sub_steps(3.0 / 7.0, 0.15), 3);
        assert_eq!(sub_steps(1.0 / (7.0 / 3.0), 0.15), 3);
        assert_eq!(sub_steps(0.3, 0.15), 2);
        assert_eq!(sub_steps(0.31, 0.15), 3);
        assert_eq!(sub_steps(5.0 * (1.0 / 7.0f32) as f64, (1.0 / 7.0f32) as f64), 5);
        assert_eq!(sub_steps(0.0, 0.15), 0);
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
