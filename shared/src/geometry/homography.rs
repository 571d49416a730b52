//! Plane-to-plane homographies (3x3), applied to points and estimated from point pairs.

use nalgebra::{Matrix3, SMatrix, SVector, SymmetricEigen, Vector3};
use thiserror::Error;

use super::bbox::ImagePoint;

/// Why a homography could not be estimated.
#[derive(Debug, Error, PartialEq)]
pub enum HomographyError {
    #[error("need at least 4 point pairs, got {0}")]
    TooFewPoints(usize),
    #[error("{source_points} source points but {target_points} target points")]
    LengthMismatch { source_points: usize, target_points: usize },
    #[error("points are degenerate (coincident or collinear): no unique homography")]
    Degenerate,
}

/// A projective map of the plane, `p' ~ H p` in homogeneous coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Homography(Matrix3<f64>);

impl Homography {
    /// Wraps a matrix; `None` if it is singular (or not finite).
    pub fn from_matrix(m: Matrix3<f64>) -> Option<Self> {
        let det = m.determinant();
        (det.is_finite() && det.abs() > f64::MIN_POSITIVE).then_some(Self(m))
    }

    /// The 3x3 matrix.
    pub fn matrix(&self) -> &Matrix3<f64> {
        &self.0
    }

    /// Maps a point; `None` if it maps to infinity (on the vanishing line).
    pub fn apply(&self, p: &ImagePoint) -> Option<ImagePoint> {
        let q = self.0 * Vector3::new(p.x, p.y, 1.0);
        (q.z.abs() > 1e-12 * (q.x.abs() + q.y.abs()).max(1.0)).then(|| ImagePoint::new(q.x / q.z, q.y / q.z))
    }

    /// The inverse map.
    pub fn inverse(&self) -> Homography {
        // from_matrix rejected singular matrices, so the inverse exists.
        Homography(self.0.try_inverse().expect("homography is invertible"))
    }

    /// This homography scaled so that its bottom-right entry is 1 (where that entry is not 0).
    pub fn normalized(&self) -> Homography {
        let s = self.0[(2, 2)];
        if s.abs() > 1e-15 { Homography(self.0 / s) } else { *self }
    }

    /// Estimates the homography mapping `source[i]` to `target[i]` from four or more pairs, as
    /// OpenCV's `findHomography` does with method 0 (no RANSAC): the normalised DLT
    /// ([`Self::estimate_dlt`]) refined by Levenberg-Marquardt on the reprojection error in the
    /// target plane. With exactly four pairs the two steps agree.
    pub fn estimate(source: &[ImagePoint], target: &[ImagePoint]) -> Result<Homography, HomographyError> {
        let initial = Self::estimate_dlt(source, target)?;
        Ok(refine(initial, source, target))
    }

    /// The normalised direct linear transform alone: each point set is shifted to its centroid
    /// and scaled per axis by its mean absolute deviation (OpenCV's normalisation), and H is the
    /// eigenvector of the smallest eigenvalue of `A^T A`.
    pub fn estimate_dlt(source: &[ImagePoint], target: &[ImagePoint]) -> Result<Homography, HomographyError> {
        if source.len() != target.len() {
            return Err(HomographyError::LengthMismatch {
                source_points: source.len(),
                target_points: target.len(),
            });
        }
        if source.len() < 4 {
            return Err(HomographyError::TooFewPoints(source.len()));
        }
        let (src_norm, _) = normalization(source)?;
        let (dst_norm, dst_denorm) = normalization(target)?;
        let mut ata = SMatrix::<f64, 9, 9>::zeros();
        for (s, d) in source.iter().zip(target) {
            let s = src_norm * Vector3::new(s.x, s.y, 1.0);
            let d = dst_norm * Vector3::new(d.x, d.y, 1.0);
            let (x, y, u, v) = (s.x, s.y, d.x, d.y);
            let rows = [
                SVector::<f64, 9>::from([x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y, -u]),
                SVector::<f64, 9>::from([0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y, -v]),
            ];
            for r in &rows {
                ata += r * r.transpose();
            }
        }
        let eig = SymmetricEigen::new(ata);
        let (smallest, _) = eig
            .eigenvalues
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .expect("9 eigenvalues");
        // A second (near-)zero eigenvalue means the pairs do not fix H uniquely.
        let mut sorted: Vec<f64> = eig.eigenvalues.iter().copied().collect();
        sorted.sort_by(f64::total_cmp);
        if sorted[1] <= 1e-10 * sorted[8] {
            return Err(HomographyError::Degenerate);
        }
        let h = eig.eigenvectors.column(smallest);
        let h0 = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
        let m = dst_denorm * h0 * src_norm;
        Homography::from_matrix(m)
            .map(|h| h.normalized())
            .ok_or(HomographyError::Degenerate)
    }
}

/// OpenCV's point normalisation: translate to the centroid, scale each axis by the inverse
/// of its mean absolute deviation. Returns the normalising matrix and its inverse.
fn normalization(points: &[ImagePoint]) -> Result<(Matrix3<f64>, Matrix3<f64>), HomographyError> {
    let n = points.len() as f64;
    let cx = points.iter().map(|p| p.x).sum::<f64>() / n;
    let cy = points.iter().map(|p| p.y).sum::<f64>() / n;
    let sx = points.iter().map(|p| (p.x - cx).abs()).sum::<f64>() / n;
    let sy = points.iter().map(|p| (p.y - cy).abs()).sum::<f64>() / n;
    if sx < f64::EPSILON || sy < f64::EPSILON {
        return Err(HomographyError::Degenerate);
    }
    let (kx, ky) = (1.0 / sx, 1.0 / sy);
    let norm = Matrix3::new(kx, 0.0, -cx * kx, 0.0, ky, -cy * ky, 0.0, 0.0, 1.0);
    let denorm = Matrix3::new(sx, 0.0, cx, 0.0, sy, cy, 0.0, 0.0, 1.0);
    Ok((norm, denorm))
}

/// Levenberg-Marquardt on the eight free entries of H (H[2][2] = 1), minimising the summed
/// squared distance between `H source[i]` and `target[i]`.
fn refine(initial: Homography, source: &[ImagePoint], target: &[ImagePoint]) -> Homography {
    let h = initial.normalized().0;
    if h[(2, 2)].abs() < 1e-15 {
        return initial;
    }
    let mut params = SVector::<f64, 8>::from([
        h[(0, 0)],
        h[(0, 1)],
        h[(0, 2)],
        h[(1, 0)],
        h[(1, 1)],
        h[(1, 2)],
        h[(2, 0)],
        h[(2, 1)],
    ]);
    let residual = |p: &SVector<f64, 8>| -> Option<f64> {
        let mut sum = 0.0;
        for (s, d) in source.iter().zip(target) {
            let w = p[6] * s.x + p[7] * s.y + 1.0;
            if w.abs() < 1e-15 {
                return None;
            }
            let u = (p[0] * s.x + p[1] * s.y + p[2]) / w - d.x;
            let v = (p[3] * s.x + p[4] * s.y + p[5]) / w - d.y;
            sum += u * u + v * v;
        }
        Some(sum)
    };
    let Some(mut error) = residual(&params) else {
        return initial;
    };
    let mut lambda = 1e-3;
    for _ in 0..100 {
        let mut jtj = SMatrix::<f64, 8, 8>::zeros();
        let mut jtr = SVector::<f64, 8>::zeros();
        for (s, d) in source.iter().zip(target) {
            let w = params[6] * s.x + params[7] * s.y + 1.0;
            let u = (params[0] * s.x + params[1] * s.y + params[2]) / w;
            let v = (params[3] * s.x + params[4] * s.y + params[5]) / w;
            let ju = SVector::<f64, 8>::from([s.x / w, s.y / w, 1.0 / w, 0.0, 0.0, 0.0, -u * s.x / w, -u * s.y / w]);
            let jv = SVector::<f64, 8>::from([0.0, 0.0, 0.0, s.x / w, s.y / w, 1.0 / w, -v * s.x / w, -v * s.y / w]);
            jtj += ju * ju.transpose() + jv * jv.transpose();
            jtr += ju * (u - d.x) + jv * (v - d.y);
        }
        let mut improved = false;
        while lambda < 1e12 {
            let mut a = jtj;
            for i in 0..8 {
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
            }
            let Some(step) = a.cholesky().map(|c| c.solve(&(-jtr))) else {
                lambda *= 10.0;
                continue;
            };
            let candidate = params + step;
            match residual(&candidate) {
                Some(e) if e <= error => {
                    let converged = error - e <= 1e-15 * error.max(1e-30) || step.norm() <= 1e-14 * params.norm();
                    params = candidate;
                    error = e;
                    lambda = (lambda / 10.0).max(1e-12);
                    improved = !converged;
                    break;
                }
                _ => lambda *= 10.0,
            }
        }
        if !improved {
            break;
        }
    }
    let m = Matrix3::new(
        params[0], params[1], params[2], params[3], params[4], params[5], params[6], params[7], 1.0,
    );
    Homography::from_matrix(m).unwrap_or(initial)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng, rngs::StdRng};

    fn known() -> Homography {
        Homography::from_matrix(Matrix3::new(1.2, 0.1, 30.0, -0.05, 0.9, 12.0, 1e-4, 2e-4, 1.0)).unwrap()
    }

    fn grid() -> Vec<ImagePoint> {
        (0..5)
            .flat_map(|i| (0..4).map(move |j| ImagePoint::new(100.0 * i as f64, 80.0 * j as f64)))
            .collect()
    }

    #[test]
    fn four_exact_pairs_recover_the_homography() {
        let h = known();
        let src = [
            ImagePoint::new(0.0, 0.0),
            ImagePoint::new(500.0, 0.0),
            ImagePoint::new(500.0, 400.0),
            ImagePoint::new(0.0, 400.0),
        ];
        let dst: Vec<_> = src.iter().map(|p| h.apply(p).unwrap()).collect();
        let est = Homography::estimate(&src, &dst).unwrap();
        assert!((est.matrix() - h.matrix()).abs().max() < 1e-9, "{est:?}");
        let back = est.inverse();
        for (s, d) in src.iter().zip(&dst) {
            assert!((back.apply(d).unwrap() - s).norm() < 1e-9);
        }
    }

    #[test]
    fn refinement_reduces_reprojection_error_on_noisy_pairs() {
        let h = known();
        let mut rng = StdRng::seed_from_u64(7);
        let src = grid();
        let dst: Vec<_> = src
            .iter()
            .map(|p| {
                let q = h.apply(p).unwrap();
                ImagePoint::new(q.x + rng.random_range(-1.0..1.0), q.y + rng.random_range(-1.0..1.0))
            })
            .collect();
        let err = |h: &Homography| -> f64 {
            src.iter()
                .zip(&dst)
                .map(|(s, d)| (h.apply(s).unwrap() - d).norm_squared())
                .sum()
        };
        let dlt = Homography::estimate_dlt(&src, &dst).unwrap();
        let lm = Homography::estimate(&src, &dst).unwrap();
        assert!(err(&lm) <= err(&dlt));
        // Both stay close to the true map: noise of +-1 px moves points well under 1 px.
        for p in &src {
            assert!((lm.apply(p).unwrap() - h.apply(p).unwrap()).norm() < 1.0);
        }
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        let line: Vec<_> = (0..6).map(|i| ImagePoint::new(i as f64, 2.0 * i as f64)).collect();
        assert_eq!(Homography::estimate(&line, &line), Err(HomographyError::Degenerate));
        assert_eq!(
            Homography::estimate(&line[..3], &line[..3]),
            Err(HomographyError::TooFewPoints(3))
        );
        assert!(matches!(
            Homography::estimate(&line, &line[..5]),
            Err(HomographyError::LengthMismatch { .. })
        ));
    }
}
