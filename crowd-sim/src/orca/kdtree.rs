//! RVO2's kd-trees: over agents (rebuilt every step, leaves of at most 10 agents) and over
//! obstacle edges (built once; edges crossing a splitting line are split, as in RVO2, which
//! adds vertices to the obstacle list).

use super::linear_program::RVO_EPSILON;
use super::obstacle::ObstacleVertex;
use super::vector::{Vec2, det, left_of};

const MAX_LEAF_SIZE: usize = 10;

#[derive(Clone, Copy, Debug, Default)]
struct AgentNode {
    begin: usize,
    end: usize,
    left: usize,
    right: usize,
    max_x: f32,
    max_y: f32,
    min_x: f32,
    min_y: f32,
}

/// The agent kd-tree. `order` keeps its permutation between steps, as RVO2's does, so
/// neighbour search visits agents in the same order.
#[derive(Clone, Debug, Default)]
pub struct AgentTree {
    order: Vec<usize>,
    nodes: Vec<AgentNode>,
}

impl AgentTree {
    /// Rebuilds the tree over `positions` (agent index -> position).
    pub fn build(&mut self, positions: &[Vec2]) {
        if self.order.len() < positions.len() {
            self.order.extend(self.order.len()..positions.len());
            self.nodes.resize(2 * self.order.len() - 1, AgentNode::default());
        }
        if !self.order.is_empty() {
            self.build_recursive(positions, 0, self.order.len(), 0);
        }
    }

    fn build_recursive(&mut self, pos: &[Vec2], begin: usize, end: usize, node: usize) {
        let first = pos[self.order[begin]];
        let mut n = AgentNode {
            begin,
            end,
            min_x: first.x,
            max_x: first.x,
            min_y: first.y,
            max_y: first.y,
            ..Default::default()
        };
        for &a in &self.order[begin + 1..end] {
            let p = pos[a];
            n.max_x = n.max_x.max(p.x);
            n.min_x = n.min_x.min(p.x);
            n.max_y = n.max_y.max(p.y);
            n.min_y = n.min_y.min(p.y);
        }
        self.nodes[node] = n;
        if end - begin > MAX_LEAF_SIZE {
            let vertical = n.max_x - n.min_x > n.max_y - n.min_y;
            let split = if vertical {
                0.5 * (n.max_x + n.min_x)
            } else {
                0.5 * (n.max_y + n.min_y)
            };
            let coord = |p: Vec2| if vertical { p.x } else { p.y };
            let (mut left, mut right) = (begin, end);
            while left < right {
                while left < right && coord(pos[self.order[left]]) < split {
                    left += 1;
                }
                while right > left && coord(pos[self.order[right - 1]]) >= split {
                    right -= 1;
                }
                if left < right {
                    self.order.swap(left, right - 1);
                    left += 1;
                    right -= 1;
                }
            }
            if left == begin {
                left += 1;
            }
            let (l, r) = (node + 1, node + 2 * (left - begin));
            self.nodes[node].left = l;
            self.nodes[node].right = r;
            self.build_recursive(pos, begin, left, l);
            self.build_recursive(pos, left, end, r);
        }
    }

    /// Visits agents that may lie within `range_sq` of `p`, nearest subtrees first; `visit`
    /// may shrink the range (RVO2 does once an agent has `max_neighbors`).
    pub fn query(&self, p: Vec2, range_sq: &mut f32, visit: &mut impl FnMut(usize, &mut f32)) {
        if !self.order.is_empty() {
            self.query_recursive(p, range_sq, 0, visit);
        }
    }

    fn dist_sq_to(&self, node: usize, p: Vec2) -> f32 {
        let n = &self.nodes[node];
        let sq = |v: f32| v * v;
        sq(0f32.max(n.min_x - p.x))
            + sq(0f32.max(p.x - n.max_x))
            + sq(0f32.max(n.min_y - p.y))
            + sq(0f32.max(p.y - n.max_y))
    }

    fn query_recursive(&self, p: Vec2, range_sq: &mut f32, node: usize, visit: &mut impl FnMut(usize, &mut f32)) {
        let n = self.nodes[node];
        if n.end - n.begin <= MAX_LEAF_SIZE {
            for &a in &self.order[n.begin..n.end] {
                visit(a, range_sq);
            }
            return;
        }
        let dl = self.dist_sq_to(n.left, p);
        let dr = self.dist_sq_to(n.right, p);
        if dl < dr {
            if dl < *range_sq {
                self.query_recursive(p, range_sq, n.left, visit);
                if dr < *range_sq {
                    self.query_recursive(p, range_sq, n.right, visit);
                }
            }
        } else if dr < *range_sq {
            self.query_recursive(p, range_sq, n.right, visit);
            if dl < *range_sq {
                self.query_recursive(p, range_sq, n.left, visit);
            }
        }
    }
}

#[derive(Clone, Debug)]
struct ObstacleNode {
    obstacle: usize,
    left: Option<usize>,
    right: Option<usize>,
}

/// The obstacle kd-tree (a BSP tree over obstacle edges).
#[derive(Clone, Debug, Default)]
pub struct ObstacleTree {
    nodes: Vec<ObstacleNode>,
    root: Option<usize>,
}

/// The (max, min) pair RVO2 compares split qualities by.
fn balance(a: usize, b: usize) -> (usize, usize) {
    (a.max(b), a.min(b))
}

impl ObstacleTree {
    /// Builds the tree over every vertex in `obstacles`, splitting edges that cross a chosen
    /// splitting line (new vertices are appended to `obstacles`).
    pub fn build(obstacles: &mut Vec<ObstacleVertex>) -> ObstacleTree {
        let mut tree = ObstacleTree::default();
        let all: Vec<usize> = (0..obstacles.len()).collect();
        tree.root = tree.build_recursive(obstacles, &all);
        tree
    }

    fn build_recursive(&mut self, obs: &mut Vec<ObstacleVertex>, list: &[usize]) -> Option<usize> {
        if list.is_empty() {
            return None;
        }
        let (mut optimal, mut min_left, mut min_right) = (0, list.len(), list.len());
        for (i, &oi) in list.iter().enumerate() {
            let (mut left_size, mut right_size) = (0, 0);
            let (i1, i2) = (obs[oi].point, obs[obs[oi].next].point);
            for (j, &oj) in list.iter().enumerate() {
                if i == j {
                    continue;
                }
                let j1 = left_of(i1, i2, obs[oj].point);
                let j2 = left_of(i1, i2, obs[obs[oj].next].point);
                if j1 >= -RVO_EPSILON && j2 >= -RVO_EPSILON {
                    left_size += 1;
                } else if j1 <= RVO_EPSILON && j2 <= RVO_EPSILON {
                    right_size += 1;
                } else {
                    left_size += 1;
                    right_size += 1;
                }
                if balance(left_size, right_size) >= balance(min_left, min_right) {
                    break;
                }
            }
            if balance(left_size, right_size) < balance(min_left, min_right) {
                min_left = left_size;
                min_right = right_size;
                optimal = i;
            }
        }
        let oi = list[optimal];
        let (i1, i2) = (obs[oi].point, obs[obs[oi].next].point);
        let (mut left, mut right) = (Vec::with_capacity(min_left), Vec::with_capacity(min_right));
        for (j, &oj) in list.iter().enumerate() {
            if j == optimal {
                continue;
            }
            let j_next = obs[oj].next;
            let (p1, p2) = (obs[oj].point, obs[j_next].point);
            let j1 = left_of(i1, i2, p1);
            let j2 = left_of(i1, i2, p2);
            if j1 >= -RVO_EPSILON && j2 >= -RVO_EPSILON {
                left.push(oj);
            } else if j1 <= RVO_EPSILON && j2 <= RVO_EPSILON {
                right.push(oj);
            } else {
                // Split edge j where it crosses line i.
                let t = det(i2 - i1, p1 - i1) / det(i2 - i1, p1 - p2);
                let split = p1 + t * (p2 - p1);
                let new = obs.len();
                obs.push(ObstacleVertex {
                    point: split,
                    unit_dir: obs[oj].unit_dir,
                    next: j_next,
                    prev: oj,
                    convex: true,
                });
                obs[oj].next = new;
                obs[j_next].prev = new;
                if j1 > 0.0 {
                    left.push(oj);
                    right.push(new);
                } else {
                    right.push(oj);
                    left.push(new);
                }
            }
        }
        let node = self.nodes.len();
        self.nodes.push(ObstacleNode {
            obstacle: oi,
            left: None,
            right: None,
        });
        let l = self.build_recursive(obs, &left);
        let r = self.build_recursive(obs, &right);
        self.nodes[node].left = l;
        self.nodes[node].right = r;
        Some(node)
    }

    /// Visits obstacle edges within `range_sq` of `p` that face it, in RVO2's order.
    pub fn query(&self, obs: &[ObstacleVertex], p: Vec2, range_sq: f32, visit: &mut impl FnMut(usize)) {
        self.query_recursive(obs, p, range_sq, self.root, visit);
    }

    fn query_recursive(
        &self,
        obs: &[ObstacleVertex],
        p: Vec2,
        range_sq: f32,
        node: Option<usize>,
        visit: &mut impl FnMut(usize),
    ) {
        let Some(node) = node else { return };
        let n = &self.nodes[node];
        let (o1, o2) = (&obs[n.obstacle], &obs[obs[n.obstacle].next]);
        let agent_left_of_line = left_of(o1.point, o2.point, p);
        self.query_recursive(
            obs,
            p,
            range_sq,
            if agent_left_of_line >= 0.0 { n.left } else { n.right },
            visit,
        );
        let dist_sq_line = agent_left_of_line * agent_left_of_line / (o2.point - o1.point).abs_sq();
        if dist_sq_line < range_sq {
            if agent_left_of_line < 0.0 {
                // Only an obstacle the agent is on the right of (and so can see) counts.
                visit(n.obstacle);
            }
            self.query_recursive(
                obs,
                p,
                range_sq,
                if agent_left_of_line >= 0.0 { n.right } else { n.left },
                visit,
            );
        }
    }
}
