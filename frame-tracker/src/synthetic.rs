//! Generated detections of people walking, for benchmarks (`frame-tracker bench`, criterion).

use crate::Detection;

/// `n` people's detections in `frame` of a 768x576 view: on a grid, walking at different
/// speeds, bouncing off the edges; each person's detection is missing every 10th frame.
pub fn walking_people(n: usize, frame: u32, out: &mut Vec<Detection>) {
    out.clear();
    for k in 0..n {
        // Every 10th frame person k's detection is missing (k-dependent), as detectors miss.
        if (frame as usize + k).is_multiple_of(10) {
            continue;
        }
        let (col, row) = ((k % 8) as f32, (k / 8) as f32);
        let h = 60.0 + 8.0 * row;
        let speed = 0.5 + 0.1 * (k % 5) as f32;
        let span = 700.0 - 30.0;
        let t = (col * 85.0 + speed * frame as f32) % (2.0 * span);
        let x = 15.0 + if t < span { t } else { 2.0 * span - t };
        let y = 120.0 + 90.0 * row;
        out.push(Detection {
            x: x - 0.2 * h,
            y: y - h,
            w: 0.4 * h,
            h,
            score: 1.0,
        });
    }
}
