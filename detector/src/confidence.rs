//! The detector's confidence map, which the tracker's observation model uses (the seed paper's
//! Eq. 5, after Breitenstein et al.): for each map cell, the best score of any window whose foot
//! point (bottom centre) falls in it, over all pyramid levels, squashed to [0, 1] by a logistic
//! around the hit threshold. Cells are coarse (8 px by default: the window stride) so that the
//! map stays cheap to compute and to publish.

/// A confidence map over an image: `width x height` cells of `cell_px` pixels, row-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ConfidenceMap {
    pub width: usize,
    pub height: usize,
    pub cell_px: usize,
    pub cells: Vec<f32>,
}

/// How SVM scores become confidences: `1 / (1 + exp(-(score - hit_threshold) / temperature))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfidenceParams {
    pub cell_px: usize,
    /// Scores this far above the hit threshold give 0.73; the default people model scores
    /// people at about 0.5-3 and background at about -1 to -3.
    pub temperature: f32,
}

impl Default for ConfidenceParams {
    fn default() -> Self {
        ConfidenceParams {
            cell_px: 8,
            temperature: 0.5,
        }
    }
}

impl ConfidenceMap {
    /// Sizes the map for an image and clears it to 0 (no window seen).
    pub fn reset(&mut self, image_w: usize, image_h: usize, cell_px: usize) {
        let cell_px = cell_px.max(1);
        self.width = image_w.div_ceil(cell_px);
        self.height = image_h.div_ceil(cell_px);
        self.cell_px = cell_px;
        self.cells.clear();
        self.cells.resize(self.width * self.height, 0.0);
    }

    /// The cell holding image point (`x`, `y`), if it is inside the map.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<usize> {
        if x < 0.0 || y < 0.0 {
            return None;
        }
        let (cx, cy) = ((x / self.cell_px as f64) as usize, (y / self.cell_px as f64) as usize);
        (cx < self.width && cy < self.height).then(|| cy * self.width + cx)
    }

    /// The confidence at image point (`x`, `y`); 0 outside the map.
    pub fn at(&self, x: f64, y: f64) -> f32 {
        self.cell_of(x, y).map_or(0.0, |k| self.cells[k])
    }

    /// Raises every cell to the larger of its value and `other`'s (same geometry).
    pub fn max_with(&mut self, other: &ConfidenceMap) {
        for (a, b) in self.cells.iter_mut().zip(&other.cells) {
            *a = a.max(*b);
        }
    }
}

/// The logistic squashing of an SVM score.
pub fn confidence(score: f32, hit_threshold: f32, temperature: f32) -> f32 {
    1.0 / (1.0 + (-(score - hit_threshold) / temperature).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_cover_the_image_and_points_find_their_cell() {
        let mut m = ConfidenceMap::default();
        m.reset(770, 576, 8);
        assert_eq!((m.width, m.height), (97, 72));
        assert_eq!(m.cell_of(0.0, 0.0), Some(0));
        assert_eq!(m.cell_of(769.9, 575.9), Some(97 * 72 - 1));
        assert_eq!(m.cell_of(776.0, 10.0), None);
        assert_eq!(m.cell_of(-0.1, 10.0), None);
        assert!((confidence(0.0, 0.0, 0.5) - 0.5).abs() < 1e-6);
        assert!(confidence(2.0, 0.0, 0.5) > 0.98 && confidence(-2.0, 0.0, 0.5) < 0.02);
    }
}
