//! RVO2's 2-D vector in single precision, with its operations evaluated in the same order as
//! RVO2's C++ so results agree bit for bit where the compiler does not reorder.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A 2-D vector (f32, as RVO2).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec2 {
    pub x: f32,
    pub y: f32,
}

impl Vec2 {
    pub const ZERO: Vec2 = Vec2 { x: 0.0, y: 0.0 };

    pub const fn new(x: f32, y: f32) -> Vec2 {
        Vec2 { x, y }
    }

    /// Dot product (RVO2's `operator*` between vectors).
    #[inline]
    pub fn dot(self, o: Vec2) -> f32 {
        self.x * o.x + self.y * o.y
    }

    /// Squared length.
    #[inline]
    pub fn abs_sq(self) -> f32 {
        self.dot(self)
    }

    /// Length.
    #[inline]
    pub fn abs(self) -> f32 {
        self.abs_sq().sqrt()
    }

    /// Unit vector (undefined for zero, as in RVO2).
    #[inline]
    pub fn normalize(self) -> Vec2 {
        self / self.abs()
    }
}

/// Determinant of the 2x2 matrix with columns `a` and `b`.
#[inline]
pub fn det(a: Vec2, b: Vec2) -> f32 {
    a.x * b.y - a.y * b.x
}

/// Signed distance-like measure of `c` left of the line `a -> b` (RVO2's `leftOf`).
#[inline]
pub fn left_of(a: Vec2, b: Vec2, c: Vec2) -> f32 {
    det(a - c, b - a)
}

/// Squared distance from `c` to the segment `a -> b`.
#[inline]
pub fn dist_sq_point_segment(a: Vec2, b: Vec2, c: Vec2) -> f32 {
    let r = (c - a).dot(b - a) / (b - a).abs_sq();
    if r < 0.0 {
        (c - a).abs_sq()
    } else if r > 1.0 {
        (c - b).abs_sq()
    } else {
        (c - (a + r * (b - a))).abs_sq()
    }
}

impl Add for Vec2 {
    type Output = Vec2;
    #[inline]
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}

impl Sub for Vec2 {
    type Output = Vec2;
    #[inline]
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}

impl Neg for Vec2 {
    type Output = Vec2;
    #[inline]
    fn neg(self) -> Vec2 {
        Vec2::new(-self.x, -self.y)
    }
}

impl Mul<f32> for Vec2 {
    type Output = Vec2;
    #[inline]
    fn mul(self, s: f32) -> Vec2 {
        Vec2::new(self.x * s, self.y * s)
    }
}

impl Mul<Vec2> for f32 {
    type Output = Vec2;
    #[inline]
    fn mul(self, v: Vec2) -> Vec2 {
        Vec2::new(self * v.x, self * v.y)
    }
}

impl Div<f32> for Vec2 {
    type Output = Vec2;
    /// RVO2 divides by multiplying with the reciprocal; so do we, to round the same way.
    #[inline]
    fn div(self, s: f32) -> Vec2 {
        let inv = 1.0 / s;
        Vec2::new(self.x * inv, self.y * inv)
    }
}
