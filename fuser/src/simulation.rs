//! Eq. 11: the simulation term of a candidate position, from the crowd simulator's possible
//! positions Q_k of pedestrian k.
//!
//! The paper sums zero-mean normal densities of g - q over q in Q_k. Here each density is taken
//! relative to its peak and the sum divided by |Q_k|, so sim(g) is in [0, 1] whatever the
//! number of samples: 1 when every sample sits at g, about 0 when none is within a few sigma.
//!
//! Speed: a pedestrian seen by three views has 6N candidates and 2N samples, 120,000 densities
//! at N = 100. Samples closer than sigma / 5 are merged into their centroid with their count as
//! weight before summing (ORCA's samples bunch: a fifth of them are stops at the same place).
//! Replacing a cell's samples by their centroid cancels the first-order error, leaving about
//! (cell / sigma)^2 / 12 = 0.3% of the density at worst; distinct samples stay exact.

use crowdtrack_shared::messages::GroundSample;
use multiversion::multiversion;

/// Every pedestrian's samples of one frame, grouped by pedestrian id, merged per cell of
/// `cell` metres, coordinates apart (structure of arrays) for the kernel sums.
#[derive(Clone, Debug)]
pub struct SampleIndex {
    cell: f64,
    /// (pedestrian id, first merged sample, merged samples, samples), sorted by id.
    ranges: Vec<(u32, u32, u32, u32)>,
    xs: Vec<f32>,
    ys: Vec<f32>,
    /// How many samples each merged sample stands for.
    ws: Vec<f32>,
    scratch: Vec<(u64, f64, f64)>,
}

/// One pedestrian's samples Q_k (metres), merged: `ws[i]` samples at (`xs[i]`, `ys[i]`).
#[derive(Clone, Copy, Debug)]
pub struct Samples<'a> {
    pub xs: &'a [f32],
    pub ys: &'a [f32],
    pub ws: &'a [f32],
    /// |Q_k|: the samples before merging.
    pub count: u32,
}

impl Samples<'_> {
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The mean sample position.
    pub fn mean(&self) -> Option<(f64, f64)> {
        if self.is_empty() {
            return None;
        }
        let n = self.count as f64;
        let (mut x, mut y) = (0.0, 0.0);
        for i in 0..self.xs.len() {
            x += self.ws[i] as f64 * self.xs[i] as f64;
            y += self.ws[i] as f64 * self.ys[i] as f64;
        }
        Some((x / n, y / n))
    }
}

impl SampleIndex {
    /// An index merging samples within cells of `cell` metres (0: never merge).
    pub fn new(cell: f64) -> SampleIndex {
        SampleIndex {
            cell,
            ranges: Vec::new(),
            xs: Vec::new(),
            ys: Vec::new(),
            ws: Vec::new(),
            scratch: Vec::new(),
        }
    }

    pub fn clear(&mut self) {
        self.ranges.clear();
        self.xs.clear();
        self.ys.clear();
        self.ws.clear();
    }

    /// Refills the index from a samples message: consecutive runs of `per_pedestrian`
    /// records, one run per pedestrian (buffers are reused). Non-finite samples are left out.
    pub fn fill(&mut self, samples: &[GroundSample], per_pedestrian: usize) {
        self.clear();
        if per_pedestrian == 0 {
            return;
        }
        let inv = if self.cell > 0.0 { 1.0 / self.cell } else { 0.0 };
        for run in samples.chunks(per_pedestrian) {
            self.scratch.clear();
            for s in run.iter().filter(|s| s.x.is_finite() && s.y.is_finite()) {
                // The cell's column and row in one key (cells 2^-32 apart wrap: never within
                // a pedestrian's samples).
                let key = if inv > 0.0 {
                    let (cx, cy) = ((s.x * inv).floor() as i64 as u64, (s.y * inv).floor() as i64 as u64);
                    (cx << 32) ^ (cy & 0xFFFF_FFFF)
                } else {
                    self.scratch.len() as u64
                };
                self.scratch.push((key, s.x, s.y));
            }
            // Equal keys keep the input's order (a stable sort), so sums are reproducible.
            self.scratch.sort_by_key(|c| c.0);
            let start = self.xs.len() as u32;
            for cell in self.scratch.chunk_by(|a, b| a.0 == b.0) {
                let n = cell.len() as f64;
                self.xs.push((cell.iter().map(|c| c.1).sum::<f64>() / n) as f32);
                self.ys.push((cell.iter().map(|c| c.2).sum::<f64>() / n) as f32);
                self.ws.push(n as f32);
            }
            self.ranges.push((
                run[0].pedestrian_id,
                start,
                self.xs.len() as u32 - start,
                self.scratch.len() as u32,
            ));
        }
        self.ranges.sort_by_key(|r| r.0);
    }

    /// Pedestrians with samples.
    pub fn pedestrians(&self) -> usize {
        self.ranges.len()
    }

    /// The samples of pedestrian `id`, if the simulator gave any.
    pub fn of(&self, id: u32) -> Option<Samples<'_>> {
        let k = self.ranges.binary_search_by_key(&id, |r| r.0).ok()?;
        let (_, start, len, count) = self.ranges[k];
        let r = start as usize..(start + len) as usize;
        (count > 0).then(|| Samples {
            xs: &self.xs[r.clone()],
            ys: &self.ys[r.clone()],
            ws: &self.ws[r],
            count,
        })
    }
}

/// Eq. 11 at `g`: the mean over Q_k of exp(-|g - q|^2 / (2 sigma^2)), in [0, 1].
pub fn sim(g: (f64, f64), samples: Samples, sigma: f64) -> f64 {
    if samples.is_empty() {
        return 0.0;
    }
    // exp(-|d|^2 / 2 sigma^2) = 2^(-|d|^2 log2(e) / 2 sigma^2).
    let k = (std::f64::consts::LOG2_E * 0.5 / (sigma * sigma)) as f32;
    kernel_sum(g.0 as f32, g.1 as f32, samples.xs, samples.ys, samples.ws, k) as f64 / samples.count as f64
}

/// sum over q of w_q 2^(-k |g - q|^2), eight lanes at a time.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
fn kernel_sum(gx: f32, gy: f32, xs: &[f32], ys: &[f32], ws: &[f32], k: f32) -> f32 {
    const LANES: usize = 8;
    let mut acc = [0.0f32; LANES];
    let (cx, cy, cw) = (xs.chunks_exact(LANES), ys.chunks_exact(LANES), ws.chunks_exact(LANES));
    let (rx, ry, rw) = (cx.remainder(), cy.remainder(), cw.remainder());
    for ((bx, by), bw) in cx.zip(cy).zip(cw) {
        for l in 0..LANES {
            let (dx, dy) = (gx - bx[l], gy - by[l]);
            acc[l] += bw[l] * exp2_neg(k * (dx * dx + dy * dy));
        }
    }
    let mut total: f32 = acc.iter().sum();
    for ((x, y), w) in rx.iter().zip(ry).zip(rw) {
        let (dx, dy) = (gx - x, gy - y);
        total += w * exp2_neg(k * (dx * dx + dy * dy));
    }
    total
}

/// 2^-t for t >= 0 to a relative error below 5e-7, written so that loops of it vectorise (no
/// float-to-int conversion): 2^-t = 2^-n 2^f with n the nearest integer (found by adding
/// 1.5 2^23, which leaves it in the low mantissa bits) set in the exponent bits, and 2^f,
/// |f| <= 1/2, a degree-6 Taylor polynomial of e^(f ln 2). Flushes to 2^-126 beyond t = 126.
#[inline(always)]
fn exp2_neg(t: f32) -> f32 {
    const SHIFT: f32 = 12_582_912.0;
    const C: [f32; 6] = [
        std::f32::consts::LN_2,
        0.240_226_5,     // ln2^2 / 2
        0.055_504_11,    // ln2^3 / 6
        0.009_618_129,   // ln2^4 / 24
        0.001_333_355_8, // ln2^5 / 120
        0.000_154_035_3, // ln2^6 / 720
    ];
    let t = t.min(126.0);
    let big = t + SHIFT;
    let n = big - SHIFT;
    let f = n - t;
    let p = 1.0 + f * (C[0] + f * (C[1] + f * (C[2] + f * (C[3] + f * (C[4] + f * C[5])))));
    let n_bits = big.to_bits().wrapping_sub(SHIFT.to_bits());
    f32::from_bits((127u32.wrapping_sub(n_bits)) << 23) * p
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(id: u32, x: f64, y: f64) -> GroundSample {
        GroundSample {
            pedestrian_id: id,
            x,
            y,
            ..Default::default()
        }
    }

    #[test]
    fn the_fast_power_of_two_matches_the_library_one() {
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let t = i as f32 * 6.0e-4;
            let (a, b) = (exp2_neg(t) as f64, (-(t as f64)).exp2());
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 5e-7, "relative error {worst}");
        assert!(exp2_neg(500.0) < 1.2e-38, "flushed to the smallest normal");
    }

    #[test]
    fn sim_is_the_mean_peak_normalised_density_over_the_samples() {
        let samples = [
            sample(4, 1.0, 0.0),
            sample(4, 0.0, 2.0),
            sample(9, 50.0, 0.0),
            sample(9, 50.0, f64::NAN),
        ];
        let mut index = SampleIndex::new(0.01);
        index.fill(&samples, 2);
        assert_eq!(index.pedestrians(), 2);
        assert!(index.of(5).is_none());
        let q = index.of(4).unwrap();
        let sigma = 0.5f64;
        // By hand: (exp(-1 / (2 * 0.25)) + exp(-4 / 0.5)) / 2.
        let expected = ((-2.0f64).exp() + (-8.0f64).exp()) / 2.0;
        assert!((sim((0.0, 0.0), q, sigma) - expected).abs() < 1e-6);
        assert_eq!(index.of(9).unwrap().count, 1, "the NaN sample is left out");
        assert!((sim((50.0, 0.0), index.of(9).unwrap(), sigma) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn merging_close_samples_stays_within_a_fraction_of_a_percent() {
        // 203 samples: the vector lanes and the remainder agree with a plain sum, and merging
        // samples within sigma / 5 stays within 0.3% of it.
        let cloud: Vec<GroundSample> = (0..203)
            .map(|i| {
                let stop = if i % 5 == 0 { 0.0 } else { 0.1 };
                sample(1, (i as f64 * 0.37).sin() * 0.3, (i as f64 * 0.23).cos() * 0.2 + stop)
            })
            .collect();
        for g in [(0.0, 0.0), (0.3, 0.2), (-0.4, 0.5)] {
            let plain: f64 = cloud
                .iter()
                .map(|q| (-((q.x - g.0).powi(2) + (q.y - g.1).powi(2)) / (2.0 * 0.09)).exp())
                .sum::<f64>()
                / cloud.len() as f64;
            let mut exact = SampleIndex::new(0.0);
            exact.fill(&cloud, cloud.len());
            let fast = sim(g, exact.of(1).unwrap(), 0.3);
            assert!((fast - plain).abs() < 1e-5, "{fast} vs {plain}");
            let mut merged = SampleIndex::new(0.3 / 5.0);
            merged.fill(&cloud, cloud.len());
            let q = merged.of(1).unwrap();
            assert!(q.xs.len() < cloud.len() / 2, "{} cells", q.xs.len());
            let m = sim(g, q, 0.3);
            assert!((m - plain).abs() < 3e-3 * plain.max(0.1), "{m} vs {plain}");
            let mean = q.mean().unwrap();
            let true_mean = (
                cloud.iter().map(|s| s.x).sum::<f64>() / 203.0,
                cloud.iter().map(|s| s.y).sum::<f64>() / 203.0,
            );
            assert!((mean.0 - true_mean.0).abs() < 1e-6 && (mean.1 - true_mean.1).abs() < 1e-6);
        }
    }
}
