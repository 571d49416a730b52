//! Deterministic hashing for textures, noise and per-person choices: the same seed and
//! coordinates always give the same value, independent of thread scheduling.

/// SplitMix64's finaliser: a well-mixed 64-bit value of `x`.
#[inline]
pub fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// A hash of several integers.
#[inline]
pub fn hash3(a: u64, b: u64, c: u64) -> u64 {
    mix(mix(mix(a) ^ b) ^ c)
}

/// A value in [0, 1) from a hash.
#[inline]
pub fn unit(h: u64) -> f32 {
    (h >> 40) as f32 / (1u64 << 24) as f32
}

/// Smooth value noise in [0, 1) at a real-valued 2-D position (bilinear between hashed lattice
/// values, smoothstep weights): the grain of paving, cloth and foliage.
pub fn value_noise(seed: u64, x: f64, y: f64) -> f32 {
    let (fx, fy) = (x.floor(), y.floor());
    let (ix, iy) = (fx as i64 as u64, fy as i64 as u64);
    let (tx, ty) = ((x - fx) as f32, (y - fy) as f32);
    let (sx, sy) = (tx * tx * (3.0 - 2.0 * tx), ty * ty * (3.0 - 2.0 * ty));
    let v = |dx: u64, dy: u64| unit(hash3(seed, ix.wrapping_add(dx), iy.wrapping_add(dy)));
    let top = v(0, 0) + (v(1, 0) - v(0, 0)) * sx;
    let bottom = v(0, 1) + (v(1, 1) - v(0, 1)) * sx;
    top + (bottom - top) * sy
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_uniform_enough_and_noise_is_continuous() {
        let mean: f32 = (0..10_000).map(|i| unit(hash3(7, i, 3))).sum::<f32>() / 10_000.0;
        assert!((mean - 0.5).abs() < 0.02, "{mean}");
        let a = value_noise(1, 3.5, 2.25);
        let b = value_noise(1, 3.5 + 1e-4, 2.25);
        assert!((a - b).abs() < 1e-3);
        assert!((0.0..1.0).contains(&a));
        assert_ne!(value_noise(1, 3.5, 2.25), value_noise(2, 3.5, 2.25));
    }
}
