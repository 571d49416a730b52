//! RVO2's example scenarios, built as its C++ examples build them.

use crate::orca::{AgentParams, Simulator, Vec2};

/// The time step (seconds) of RVO2's Circle and Blocks examples; the fixtures were made with it.
pub const RVO2_TIME_STEP_S: f32 = 0.25;

/// Which example.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Scenario {
    /// Agents on a circle of radius 200 walking to the antipode (RVO2's Circle: 250 agents).
    Circle,
    /// Four groups crossing between four square obstacles (RVO2's Blocks: 100 agents).
    Blocks,
}

/// A scenario ready to run: the simulator and every agent's goal.
pub struct ScenarioRun {
    /// The crowd, stepping [`RVO2_TIME_STEP_S`] at a time.
    pub sim: Simulator,
    /// Where each agent walks to (metres).
    pub goals: Vec<Vec2>,
}

impl ScenarioRun {
    /// Sets each agent's preferred velocity towards its goal, normalised when longer than 1 (as
    /// RVO2's examples, without Blocks' random perturbation), then steps one time step.
    pub fn step(&mut self) {
        for (i, g) in self.goals.iter().enumerate() {
            let mut v = *g - self.sim.position(i);
            if v.abs_sq() > 1.0 {
                v = v.normalize();
            }
            self.sim.set_pref_velocity(i, v);
        }
        self.sim.step();
    }
}

/// Builds `scenario` with `agents` agents (Circle: any count; Blocks: rounded to 4 x k^2).
pub fn build(scenario: Scenario, agents: usize) -> ScenarioRun {
    match scenario {
        Scenario::Circle => {
            let params = AgentParams {
                neighbor_dist: 15.0,
                max_neighbors: 10,
                time_horizon: 10.0,
                time_horizon_obst: 10.0,
                radius: 1.5,
                max_speed: 2.0,
            };
            let mut sim = Simulator::new(RVO2_TIME_STEP_S, params);
            let mut goals = Vec::with_capacity(agents);
            // RVO2 places 250 agents on radius 200; larger crowds get a proportionally larger circle.
            let r = 200.0f32 * (agents as f32 / 250.0).max(1.0);
            for i in 0..agents {
                let a = i as f64 * 2.0 * std::f64::consts::PI / agents as f64;
                let p = Vec2::new(r * a.cos() as f32, r * a.sin() as f32);
                sim.add_agent(p);
                goals.push(-p);
            }
            ScenarioRun { sim, goals }
        }
        Scenario::Blocks => {
            let params = AgentParams {
                neighbor_dist: 15.0,
                max_neighbors: 10,
                time_horizon: 5.0,
                time_horizon_obst: 5.0,
                radius: 2.0,
                max_speed: 2.0,
            };
            let mut sim = Simulator::new(RVO2_TIME_STEP_S, params);
            let mut goals = Vec::new();
            let k = ((agents as f64 / 4.0).sqrt().round() as usize).max(1);
            for i in 0..k {
                for j in 0..k {
                    let (fi, fj) = (i as f32 * 10.0, j as f32 * 10.0);
                    for (p, g) in [
                        (Vec2::new(55.0 + fi, 55.0 + fj), Vec2::new(-75.0, -75.0)),
                        (Vec2::new(-55.0 - fi, 55.0 + fj), Vec2::new(75.0, -75.0)),
                        (Vec2::new(55.0 + fi, -55.0 - fj), Vec2::new(-75.0, 75.0)),
                        (Vec2::new(-55.0 - fi, -55.0 - fj), Vec2::new(75.0, 75.0)),
                    ] {
                        sim.add_agent(p);
                        goals.push(g);
                    }
                }
            }
            for poly in [
                [(-10.0, 40.0), (-40.0, 40.0), (-40.0, 10.0), (-10.0, 10.0)],
                [(10.0, 40.0), (10.0, 10.0), (40.0, 10.0), (40.0, 40.0)],
                [(10.0, -40.0), (40.0, -40.0), (40.0, -10.0), (10.0, -10.0)],
                [(-10.0, -40.0), (-10.0, -10.0), (-40.0, -10.0), (-40.0, -40.0)],
            ] {
                let v: Vec<Vec2> = poly.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
                sim.add_obstacle(&v);
            }
            sim.process_obstacles();
            ScenarioRun { sim, goals }
        }
    }
}
