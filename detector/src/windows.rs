//! Training windows: an image region resampled to the model's window size (bilinear, edges
//! clamped), and the window around an annotated person (the default people model's windows
//! leave 16 of 128 pixels above the head and below the feet).

use crate::hog::ImageView;

/// Box `(x, y, w, h)` of `img` resampled to `out_w x out_h` pixels into `out`, mirrored left to
/// right when `flip`.
pub fn sample_window(
    img: &ImageView,
    region: (f64, f64, f64, f64),
    out_w: usize,
    out_h: usize,
    flip: bool,
    out: &mut Vec<u8>,
) {
    let cn = img.channels;
    out.resize(out_w * out_h * cn, 0);
    let (x0, y0, w, h) = region;
    let clamp = |v: f64, n: usize| v.clamp(0.0, (n - 1) as f64);
    for v in 0..out_h {
        let sy = clamp(y0 + (v as f64 + 0.5) * h / out_h as f64 - 0.5, img.height);
        let (iy, fy) = (sy.floor() as usize, sy - sy.floor());
        let iy1 = (iy + 1).min(img.height - 1);
        for u in 0..out_w {
            let uu = if flip { out_w - 1 - u } else { u };
            let sx = clamp(x0 + (uu as f64 + 0.5) * w / out_w as f64 - 0.5, img.width);
            let (ix, fx) = (sx.floor() as usize, sx - sx.floor());
            let ix1 = (ix + 1).min(img.width - 1);
            for c in 0..cn {
                let p = |x: usize, y: usize| img.data[(y * img.width + x) * cn + c] as f64;
                let top = p(ix, iy) * (1.0 - fx) + p(ix1, iy) * fx;
                let bottom = p(ix, iy1) * (1.0 - fx) + p(ix1, iy1) * fx;
                out[(v * out_w + u) * cn + c] = (top * (1.0 - fy) + bottom * fy).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
}

/// The detection window (x, y, w, h) around a tight person box, with the window's aspect and
/// margins: the person's height is `1 - 2 * margin` of the window's (margin 16/128 for the
/// default people model).
pub fn window_around(person: (f64, f64, f64, f64), aspect: f64, margin: f64) -> (f64, f64, f64, f64) {
    let (x, y, w, h) = person;
    let wh = h / (1.0 - 2.0 * margin);
    let ww = wh * aspect;
    (x + w / 2.0 - ww / 2.0, y + h / 2.0 - wh / 2.0, ww, wh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_resample_and_mirror() {
        // A 4x2 grey ramp sampled at its own size is itself; mirrored, reversed.
        let data = [0u8, 10, 20, 30, 40, 50, 60, 70];
        let img = ImageView {
            width: 4,
            height: 2,
            channels: 1,
            data: &data,
        };
        let mut out = Vec::new();
        sample_window(&img, (0.0, 0.0, 4.0, 2.0), 4, 2, false, &mut out);
        assert_eq!(out, data);
        sample_window(&img, (0.0, 0.0, 4.0, 2.0), 4, 2, true, &mut out);
        assert_eq!(out, [30, 20, 10, 0, 70, 60, 50, 40]);
        let w = window_around((100.0, 50.0, 30.0, 96.0), 0.5, 16.0 / 128.0);
        assert_eq!(w, (83.0, 34.0, 64.0, 128.0));
    }
}
