//! ORCA's linear programs (van den Berg et al., "Reciprocal n-body collision avoidance", 2011):
//! find the velocity closest to the preferred one inside every half-plane and the speed disc
//! (2-D LP), or, when the half-planes leave nothing, the velocity that violates them least
//! (the 3-D fallback). Mirrors RVO2's `linearProgram1/2/3`.

use super::vector::{Vec2, det};

/// RVO2's epsilon for parallel lines and coverage tests.
pub const RVO_EPSILON: f32 = 0.00001;

/// A directed line: velocities on its left are allowed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Line {
    pub point: Vec2,
    pub direction: Vec2,
}

/// Optimises along line `line_no` subject to the earlier lines and the disc of `radius`.
fn linear_program1(
    lines: &[Line],
    line_no: usize,
    radius: f32,
    opt_velocity: Vec2,
    direction_opt: bool,
    result: &mut Vec2,
) -> bool {
    let l = lines[line_no];
    let dot_product = l.point.dot(l.direction);
    let discriminant = dot_product * dot_product + radius * radius - l.point.abs_sq();
    if discriminant < 0.0 {
        // The speed disc does not reach this line.
        return false;
    }
    let sqrt_discriminant = discriminant.sqrt();
    let mut t_left = -dot_product - sqrt_discriminant;
    let mut t_right = -dot_product + sqrt_discriminant;
    for other in &lines[..line_no] {
        let denominator = det(l.direction, other.direction);
        let numerator = det(other.direction, l.point - other.point);
        if denominator.abs() <= RVO_EPSILON {
            // (Almost) parallel lines.
            if numerator < 0.0 {
                return false;
            }
            continue;
        }
        let t = numerator / denominator;
        if denominator >= 0.0 {
            t_right = t_right.min(t);
        } else {
            t_left = t_left.max(t);
        }
        if t_left > t_right {
            return false;
        }
    }
    *result = if direction_opt {
        if opt_velocity.dot(l.direction) > 0.0 {
            l.point + t_right * l.direction
        } else {
            l.point + t_left * l.direction
        }
    } else {
        let t = l.direction.dot(opt_velocity - l.point);
        if t < t_left {
            l.point + t_left * l.direction
        } else if t > t_right {
            l.point + t_right * l.direction
        } else {
            l.point + t * l.direction
        }
    };
    true
}

/// The 2-D LP: returns the number of lines satisfied in order (all of them on success).
pub fn linear_program2(
    lines: &[Line],
    radius: f32,
    opt_velocity: Vec2,
    direction_opt: bool,
    result: &mut Vec2,
) -> usize {
    *result = if direction_opt {
        opt_velocity * radius
    } else if opt_velocity.abs_sq() > radius * radius {
        opt_velocity.normalize() * radius
    } else {
        opt_velocity
    };
    for i in 0..lines.len() {
        if det(lines[i].direction, lines[i].point - *result) > 0.0 {
            // The result violates line i.
            let temp = *result;
            if !linear_program1(lines, i, radius, opt_velocity, direction_opt, result) {
                *result = temp;
                return i;
            }
        }
    }
    lines.len()
}

/// The 3-D fallback from `begin_line` on: minimises the largest violation of the agent lines
/// while keeping the first `num_obst_lines` (obstacle) lines hard. `proj_lines` is scratch.
pub fn linear_program3(
    lines: &[Line],
    num_obst_lines: usize,
    begin_line: usize,
    radius: f32,
    result: &mut Vec2,
    proj_lines: &mut Vec<Line>,
) {
    let mut distance = 0.0f32;
    for i in begin_line..lines.len() {
        if det(lines[i].direction, lines[i].point - *result) > distance {
            // The result does not satisfy line i.
            proj_lines.clear();
            proj_lines.extend_from_slice(&lines[..num_obst_lines]);
            for j in num_obst_lines..i {
                let determinant = det(lines[i].direction, lines[j].direction);
                let point = if determinant.abs() <= RVO_EPSILON {
                    // Parallel lines.
                    if lines[i].direction.dot(lines[j].direction) > 0.0 {
                        continue;
                    }
                    0.5 * (lines[i].point + lines[j].point)
                } else {
                    lines[i].point
                        + (det(lines[j].direction, lines[i].point - lines[j].point) / determinant) * lines[i].direction
                };
                proj_lines.push(Line {
                    point,
                    direction: (lines[j].direction - lines[i].direction).normalize(),
                });
            }
            let temp = *result;
            let opt = Vec2::new(-lines[i].direction.y, lines[i].direction.x);
            if linear_program2(proj_lines, radius, opt, true, result) < proj_lines.len() {
                // In principle impossible (the result is in the feasible region of this LP by
                // definition); a floating-point error. Keep the previous result.
                *result = temp;
            }
            distance = det(lines[i].direction, lines[i].point - *result);
        }
    }
}
