//! Static polygonal obstacles as RVO2 stores them: a ring of vertices per polygon, each with
//! its successor, predecessor, the unit direction to its successor and whether it is convex.

use super::vector::{Vec2, left_of};

/// One obstacle vertex (and the edge to the next vertex).
#[derive(Clone, Debug, PartialEq)]
pub struct ObstacleVertex {
    pub point: Vec2,
    pub unit_dir: Vec2,
    pub next: usize,
    pub prev: usize,
    pub convex: bool,
}

/// Adds the polygon `vertices` (counter-clockwise for a solid obstacle, as RVO2) to `list`.
/// Returns the index of its first vertex, or `None` for fewer than two vertices.
pub fn add_polygon(list: &mut Vec<ObstacleVertex>, vertices: &[Vec2]) -> Option<usize> {
    if vertices.len() < 2 {
        return None;
    }
    let first = list.len();
    let n = vertices.len();
    for i in 0..n {
        let next_i = if i == n - 1 { 0 } else { i + 1 };
        let prev_i = if i == 0 { n - 1 } else { i - 1 };
        let convex = n == 2 || left_of(vertices[prev_i], vertices[i], vertices[next_i]) >= 0.0;
        list.push(ObstacleVertex {
            point: vertices[i],
            unit_dir: (vertices[next_i] - vertices[i]).normalize(),
            next: first + next_i,
            prev: first + prev_i,
            convex,
        });
    }
    Some(first)
}
