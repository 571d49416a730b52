//! What a person looks like in a view, as a colour signature any view can compare: a colour
//! histogram of the torso and one of the legs, taken from the middle of the person's box
//! (where the background shows least). Trackers compute it from their pixels; the fuser keeps
//! one per pedestrian to tell a person who comes back from a newcomer.

/// Levels per colour channel: the histogram of a band has `LEVELS^3` bins.
pub const LEVELS: usize = 4;
/// Bins per band.
pub const BAND_BINS: usize = LEVELS * LEVELS * LEVELS;
/// Bands per signature (torso, legs).
pub const BANDS: usize = 2;
/// Values in a signature.
pub const SIGNATURE_BINS: usize = BANDS * BAND_BINS;

/// Per band: the normalised histogram of its colours (each band sums to 1).
pub type Signature = [f32; SIGNATURE_BINS];

/// The bands' vertical extents as shares of the box height from its top, and the share of the
/// box width (centred) they sample: head, arms and the ground between the feet stay out.
const BAND_ROWS: [[f32; 2]; BANDS] = [[0.20, 0.50], [0.56, 0.88]];
const BAND_WIDTH: f32 = 0.4;
/// Samples per band: columns x rows.
const SAMPLE_COLS: usize = 6;
const SAMPLE_ROWS: usize = 10;
/// Boxes smaller than this (pixels high) hold too few pixels per band to say anything.
pub const MIN_BOX_HEIGHT_PX: f32 = 24.0;

/// The colour signature of box `b` = (x, y, w, h) (pixels, top-left corner) in a packed RGB
/// image of `width` x `height`. `None` when the box is too small or its middle is not all
/// inside the image. Each sample is spread over the 8 nearest bins (trilinear), so a colour
/// on a bin boundary does not jump between bins as the light changes a little.
pub fn colour_signature(rgb: &[u8], width: usize, height: usize, b: [f32; 4]) -> Option<Signature> {
    if !(b[3] >= MIN_BOX_HEIGHT_PX && b[2] > 0.0) || rgb.len() < width * height * 3 {
        return None;
    }
    let x0 = b[0] + b[2] * (1.0 - BAND_WIDTH) / 2.0;
    let x1 = x0 + b[2] * BAND_WIDTH;
    let y_top = b[1] + b[3] * BAND_ROWS[0][0];
    let y_bottom = b[1] + b[3] * BAND_ROWS[BANDS - 1][1];
    if x0 < 0.0 || y_top < 0.0 || x1 > width as f32 || y_bottom > height as f32 {
        return None;
    }
    let mut s = [0.0f32; SIGNATURE_BINS];
    let scale = (LEVELS - 1) as f32 / 255.0;
    for (band, rows) in BAND_ROWS.iter().enumerate() {
        let hist = &mut s[band * BAND_BINS..(band + 1) * BAND_BINS];
        for r in 0..SAMPLE_ROWS {
            let fy = rows[0] + (rows[1] - rows[0]) * (r as f32 + 0.5) / SAMPLE_ROWS as f32;
            let y = ((b[1] + fy * b[3]) as usize).min(height - 1);
            for c in 0..SAMPLE_COLS {
                let x = ((x0 + (x1 - x0) * (c as f32 + 0.5) / SAMPLE_COLS as f32) as usize).min(width - 1);
                let p = &rgb[(y * width + x) * 3..(y * width + x) * 3 + 3];
                add_trilinear(hist, [p[0] as f32 * scale, p[1] as f32 * scale, p[2] as f32 * scale]);
            }
        }
        let total: f32 = hist.iter().sum();
        hist.iter_mut().for_each(|h| *h /= total);
    }
    Some(s)
}

/// Adds one sample at fractional bin coordinates `q` (each in [0, LEVELS - 1]).
fn add_trilinear(hist: &mut [f32], q: [f32; 3]) {
    let lo = q.map(|v| (v.floor() as usize).min(LEVELS - 2));
    let t = [q[0] - lo[0] as f32, q[1] - lo[1] as f32, q[2] - lo[2] as f32];
    for corner in 0..8 {
        let mut w = 1.0;
        let mut index = 0;
        for ch in 0..3 {
            let up = (corner >> ch) & 1;
            w *= if up == 1 { t[ch] } else { 1.0 - t[ch] };
            index = index * LEVELS + lo[ch] + up;
        }
        hist[index] += w;
    }
}

/// How alike two signatures are, in [0, 1]: the mean over bands of the Bhattacharyya
/// coefficient of their histograms (1: the same colours in the same shares).
pub fn similarity(a: &Signature, b: &Signature) -> f32 {
    let mut total = 0.0;
    for band in 0..BANDS {
        let r = band * BAND_BINS..(band + 1) * BAND_BINS;
        let bc: f32 = a[r.clone()]
            .iter()
            .zip(&b[r])
            .map(|(x, y)| (x * y).max(0.0).sqrt())
            .sum();
        total += bc;
    }
    (total / BANDS as f32).clamp(0.0, 1.0)
}

/// A running mean of one person's signatures: the first observations count equally, later ones
/// with weight 1 / `horizon`, so the model follows slow changes (light, pose) without
/// forgetting. Each band still sums to 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SignatureModel {
    pub mean: Signature,
    /// Observations taken in.
    pub observations: u32,
}

impl Default for SignatureModel {
    fn default() -> Self {
        SignatureModel {
            mean: [0.0; SIGNATURE_BINS],
            observations: 0,
        }
    }
}

impl SignatureModel {
    /// Takes in one observation.
    pub fn add(&mut self, s: &Signature, horizon: u32) {
        self.observations += 1;
        let rate = 1.0 / self.observations.min(horizon.max(1)) as f32;
        for (m, v) in self.mean.iter_mut().zip(s) {
            *m += rate * (v - *m);
        }
    }

    /// Takes in another model, weighted by the observations of each.
    pub fn absorb(&mut self, other: &SignatureModel) {
        let (a, b) = (self.observations as f32, other.observations as f32);
        if b == 0.0 {
            return;
        }
        for (m, v) in self.mean.iter_mut().zip(&other.mean) {
            *m = (a * *m + b * v) / (a + b);
        }
        self.observations += other.observations;
    }

    /// Similarity to another model; `None` unless both have at least `min_observations`.
    pub fn similarity(&self, other: &SignatureModel, min_observations: u32) -> Option<f32> {
        (self.observations >= min_observations.max(1) && other.observations >= min_observations.max(1))
            .then(|| similarity(&self.mean, &other.mean))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 60 x 120 image of a person in a `top` shirt and `legs` trousers on grey.
    fn person(top: [u8; 3], legs: [u8; 3]) -> Vec<u8> {
        let (w, h) = (60, 120);
        let mut img = vec![128u8; w * h * 3];
        for y in 0..h {
            for x in 15..45 {
                let c = if y < 60 { top } else { legs };
                img[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&c);
            }
        }
        img
    }

    #[test]
    fn bands_sum_to_one_and_the_same_person_matches_best() {
        let red = person([200, 30, 30], [20, 20, 80]);
        let red_again = person([190, 40, 35], [25, 20, 90]);
        let green = person([30, 180, 40], [20, 20, 80]);
        let b = [0.0, 0.0, 60.0, 120.0];
        let s = colour_signature(&red, 60, 120, b).unwrap();
        for band in 0..BANDS {
            let sum: f32 = s[band * BAND_BINS..(band + 1) * BAND_BINS].iter().sum();
            assert!((sum - 1.0).abs() < 1e-5, "band {band} sums to {sum}");
        }
        let again = colour_signature(&red_again, 60, 120, b).unwrap();
        let other = colour_signature(&green, 60, 120, b).unwrap();
        assert!((similarity(&s, &s) - 1.0).abs() < 1e-5);
        assert!(similarity(&s, &again) > 0.9, "{}", similarity(&s, &again));
        // Same trousers, another shirt: half alike at most.
        let d = similarity(&s, &other);
        assert!(d < 0.6 && d > 0.4, "{d}");
    }

    #[test]
    fn small_or_clipped_boxes_have_no_signature() {
        let img = person([200, 30, 30], [20, 20, 80]);
        assert!(colour_signature(&img, 60, 120, [0.0, 0.0, 10.0, 20.0]).is_none());
        assert!(colour_signature(&img, 60, 120, [30.0, 0.0, 60.0, 120.0]).is_none());
        assert!(colour_signature(&img, 60, 120, [0.0, 40.0, 60.0, 120.0]).is_none());
        assert!(colour_signature(&img[..100], 60, 120, [0.0, 0.0, 60.0, 120.0]).is_none());
    }

    #[test]
    fn the_model_averages_and_needs_enough_observations() {
        let a = colour_signature(&person([200, 30, 30], [20, 20, 80]), 60, 120, [0.0, 0.0, 60.0, 120.0]).unwrap();
        let b = colour_signature(&person([30, 180, 40], [20, 20, 80]), 60, 120, [0.0, 0.0, 60.0, 120.0]).unwrap();
        let mut m = SignatureModel::default();
        m.add(&a, 10);
        m.add(&b, 10);
        let mut n = SignatureModel::default();
        n.add(&a, 10);
        assert_eq!(m.similarity(&n, 2), None);
        let s = m.similarity(&n, 1).unwrap();
        assert!(s > similarity(&a, &b) && s < 1.0);
        let total: f32 = m.mean[..BAND_BINS].iter().sum();
        assert!((total - 1.0).abs() < 1e-5);
        n.absorb(&m);
        assert_eq!(n.observations, 3);
    }
}
