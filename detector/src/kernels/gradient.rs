//! One pixel's gradient as OpenCV computes it (its arctangent polynomial and the split of the
//! magnitude between two orientation bins), the planar row the gradient kernels write, and the
//! portable colour kernel: the reference the vector kernels match bit for bit, and their tail.

/// The coefficients of OpenCV's `atan_f32` polynomial (c, c^3, c^5, c^7), in degrees.
pub(crate) const ATAN_POLY: [f32; 4] = {
    const RAD2DEG: f32 = (180.0 / std::f64::consts::PI) as f32;
    [
        0.999_787_841_279_480_7_f64 as f32 * RAD2DEG,
        -0.325_808_397_464_097_5_f64 as f32 * RAD2DEG,
        0.155_578_651_846_328_1_f64 as f32 * RAD2DEG,
        -0.044_326_555_547_921_28_f64 as f32 * RAD2DEG,
    ]
};

/// OpenCV's `atan_f32` (the polynomial behind `fastAtan2`/`cartToPolar`), in degrees [0, 360).
#[inline(always)]
fn fast_atan_deg(y: f32, x: f32) -> f32 {
    let [p1, p3, p5, p7] = ATAN_POLY;
    let (ax, ay) = (x.abs(), y.abs());
    let eps = f64::EPSILON as f32;
    let c = ax.min(ay) / (ax.max(ay) + eps);
    let c2 = c * c;
    let mut a = (((p7 * c2 + p5) * c2 + p3) * c2 + p1) * c;
    if ax < ay {
        a = 90.0 - a;
    }
    if x < 0.0 {
        a = 180.0 - a;
    }
    if y < 0.0 {
        a = 360.0 - a;
    }
    a
}

/// One pixel's gradient from its [-1, 0, 1] differences: magnitude split over two bins, and the
/// two bins (as floats; exact small integers).
#[inline(always)]
pub(super) fn orientation(dx: f32, dy: f32, angle_scale: f32, nbins: f32) -> (f32, f32, f32, f32) {
    let deg2rad = (std::f64::consts::PI / 180.0) as f32;
    let mag = (dx * dx + dy * dy).sqrt();
    let mut angle = fast_atan_deg(dy, dx) * deg2rad * angle_scale - 0.5;
    let hidx = angle.floor();
    angle -= hidx;
    let h0 = if hidx < 0.0 {
        hidx + nbins
    } else if hidx >= nbins {
        hidx - nbins
    } else {
        hidx
    };
    let h1 = if h0 + 1.0 < nbins { h0 + 1.0 } else { 0.0 };
    (mag * (1.0 - angle), mag * angle, h0, h1)
}

/// One row of gradients, planar: magnitude shares and bins per pixel.
pub(crate) struct GradientRow<'a> {
    pub m0: &'a mut [f32],
    pub m1: &'a mut [f32],
    pub b0: &'a mut [u8],
    pub b1: &'a mut [u8],
}

/// Left, right, up and down neighbours of channel `c` for pixels `a..a + w` of a row, each cut
/// to length `w` so that loops over them carry no bounds checks.
pub(crate) fn taps(rows: [&[f32]; 3], plane: usize, a: usize, w: usize, c: usize) -> [&[f32]; 4] {
    let [p, q, r] = rows.map(|s| &s[c * plane + a..]);
    [&q[..w], &q[2..w + 2], &p[1..w + 1], &r[1..w + 1]]
}

/// The colour gradient of pixels `start..` of a row from each channel's [`taps`], one at a time
/// (the reference for the vector kernel, and the tail it leaves); pixels below `simd_cols` look
/// at the channels in OpenCV's SIMD order.
#[inline(always)]
pub(crate) fn gradient_rgb_scalar(
    planes: [[&[f32]; 4]; 3],
    angle_scale: f32,
    nbins: f32,
    out: GradientRow,
    start: usize,
    simd_cols: usize,
) {
    let w = out.m0.len();
    let (m0, m1, b0, b1) = (out.m0, &mut out.m1[..w], &mut out.b0[..w], &mut out.b1[..w]);
    let [[l0, r0, u0, d0], [l1, r1, u1, d1], [l2, r2, u2, d2]] = planes;
    #[inline(always)]
    fn take(better: bool, a: (f32, f32, f32), b: (f32, f32, f32)) -> (f32, f32, f32) {
        (
            if better { b.0 } else { a.0 },
            if better { b.1 } else { a.1 },
            if better { b.2 } else { a.2 },
        )
    }
    for x in start..w {
        let g = |l: &[f32], r: &[f32], u: &[f32], d: &[f32]| {
            let (dx, dy) = (r[x] - l[x], d[x] - u[x]);
            (dx, dy, dx * dx + dy * dy)
        };
        let (red, green, blue) = (g(l0, r0, u0, d0), g(l1, r1, u1, d1), g(l2, r2, u2, d2));
        let (first, last) = if x < simd_cols { (blue, red) } else { (red, blue) };
        let best = take(first.2 < green.2, first, green);
        let best = take(best.2 < last.2, best, last);
        let (a, b, h0, h1) = orientation(best.0, best.1, angle_scale, nbins);
        (m0[x], m1[x], b0[x], b1[x]) = (a, b, h0 as u8, h1 as u8);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_atan_is_close_to_atan2_in_every_quadrant() {
        for k in 0..360 {
            let t = (k as f32 + 0.3).to_radians();
            let (y, x) = (t.sin() * 3.0, t.cos() * 3.0);
            let exact = y.atan2(x).to_degrees().rem_euclid(360.0);
            assert!(
                (fast_atan_deg(y, x) - exact).abs() < 0.02,
                "{k}: {} vs {exact}",
                fast_atan_deg(y, x)
            );
        }
    }
}
