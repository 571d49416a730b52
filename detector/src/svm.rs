//! A linear SVM for HOG training: L2-regularised, squared hinge loss, solved in the dual by
//! coordinate descent (Hsieh et al. 2008, LIBLINEAR's `-s 1`), with the bias learnt as the
//! weight of a constant feature (LIBLINEAR's `-B 1`). Deterministic: samples are visited in an
//! order shuffled by a seeded generator.

/// Training settings.
#[derive(Clone, Copy, Debug)]
pub struct SvmParams {
    /// Cost of margin violations (larger fits the training set harder).
    pub c: f64,
    /// Stop when the projected gradient's spread falls below this (LIBLINEAR's default 0.1).
    pub tolerance: f64,
    pub max_epochs: usize,
    pub seed: u64,
}

impl Default for SvmParams {
    fn default() -> Self {
        SvmParams {
            c: 0.01,
            tolerance: 0.1,
            max_epochs: 200,
            seed: 1,
        }
    }
}

/// The trained separator: `score = w . x + bias`.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearSvm {
    pub w: Vec<f32>,
    pub bias: f32,
    /// Epochs run, and whether the tolerance was reached.
    pub epochs: usize,
    pub converged: bool,
}

impl LinearSvm {
    pub fn score(&self, x: &[f32]) -> f32 {
        x.iter().zip(&self.w).map(|(a, b)| a * b).sum::<f32>() + self.bias
    }

    /// The weights followed by the bias: OpenCV's `svmDetector` layout.
    pub fn detector_vector(&self) -> Vec<f32> {
        let mut v = self.w.clone();
        v.push(self.bias);
        v
    }
}

/// SplitMix64: a small seeded generator (the SVM's visiting order, training windows), so that
/// trained models are reproducible byte for byte.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 53 bits.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Trains on `samples` (each `dim` floats, row-major) with labels `positive[i]`.
pub fn train(samples: &[f32], dim: usize, positive: &[bool], params: &SvmParams) -> LinearSvm {
    let n = positive.len();
    assert_eq!(samples.len(), n * dim, "samples are not n x dim");
    let d_ii = 1.0 / (2.0 * params.c);
    let x = |i: usize| &samples[i * dim..(i + 1) * dim];
    let y = |i: usize| if positive[i] { 1.0f64 } else { -1.0 };
    // Squared norms with the constant bias feature (1).
    let q: Vec<f64> = (0..n)
        .map(|i| x(i).iter().map(|&v| v as f64 * v as f64).sum::<f64>() + 1.0 + d_ii)
        .collect();
    let (mut w, mut b) = (vec![0.0f64; dim], 0.0f64);
    let mut alpha = vec![0.0f64; n];
    let mut order: Vec<usize> = (0..n).collect();
    let mut rng = SplitMix(params.seed);
    let (mut epochs, mut converged) = (0, false);
    while epochs < params.max_epochs {
        epochs += 1;
        for i in (1..n).rev() {
            order.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
        }
        let (mut pg_max, mut pg_min) = (f64::NEG_INFINITY, f64::INFINITY);
        for &i in &order {
            let xi = x(i);
            let wx: f64 = xi.iter().zip(&w).map(|(&a, &b)| a as f64 * b).sum::<f64>() + b;
            let g = y(i) * wx - 1.0 + d_ii * alpha[i];
            let pg = if alpha[i] == 0.0 { g.min(0.0) } else { g };
            pg_max = pg_max.max(pg);
            pg_min = pg_min.min(pg);
            if pg.abs() > 1e-12 {
                let old = alpha[i];
                alpha[i] = (alpha[i] - g / q[i]).max(0.0);
                let step = (alpha[i] - old) * y(i);
                for (wj, &v) in w.iter_mut().zip(xi) {
                    *wj += step * v as f64;
                }
                b += step;
            }
        }
        if pg_max - pg_min < params.tolerance {
            converged = true;
            break;
        }
    }
    LinearSvm {
        w: w.iter().map(|&v| v as f32).collect(),
        bias: b as f32,
        epochs,
        converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separates_two_clouds_and_is_deterministic() {
        // Points around (2, 1) and (-1, -2), a few per side, some near the boundary.
        let mut rng = SplitMix(7);
        let mut unit = || (rng.next_u64() % 1000) as f32 / 1000.0 - 0.5;
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for i in 0..200 {
            let pos = i % 2 == 0;
            let (cx, cy) = if pos { (2.0, 1.0) } else { (-1.0, -2.0) };
            xs.extend([cx + 2.0 * unit(), cy + 2.0 * unit()]);
            ys.push(pos);
        }
        let p = SvmParams {
            c: 1.0,
            ..SvmParams::default()
        };
        let svm = train(&xs, 2, &ys, &p);
        assert!(svm.converged);
        let correct = (0..200)
            .filter(|&i| (svm.score(&xs[2 * i..2 * i + 2]) > 0.0) == ys[i])
            .count();
        assert!(correct >= 198, "{correct}/200");
        assert_eq!(svm, train(&xs, 2, &ys, &p));
        assert_eq!(svm.detector_vector().len(), 3);
    }
}
