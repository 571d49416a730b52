//! ORCA (optimal reciprocal collision avoidance) as RVO2 2.0 implements it, in single
//! precision with the same operation order, so trajectories match RVO2's step for step.

mod agent;
mod kdtree;
mod linear_program;
mod obstacle;
mod simulator;
mod vector;

pub use agent::AgentParams;
pub use linear_program::{Line, RVO_EPSILON};
pub use simulator::{Simulator, sub_steps};
pub use vector::Vec2;
