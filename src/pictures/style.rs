//! Colours and id labels shared by the pictures: a palette whose neighbouring entries differ
//! clearly, the text colour that reads on a label of a given colour, and the filled label.

use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Colours in the palette before it repeats.
pub const PALETTE_LEN: usize = 64;

/// sRGB (0-255) to OKLab (L, a, b): a space in which distances follow perceived differences.
fn oklab(c: RGBColor) -> [f64; 3] {
    let lin = |u: u8| {
        let u = u as f64 / 255.0;
        if u <= 0.04045 {
            u / 12.92
        } else {
            ((u + 0.055) / 1.055).powf(2.4)
        }
    };
    let (r, g, b) = (lin(c.0), lin(c.1), lin(c.2));
    let l = (0.4122214708 * r + 0.5363325363 * g + 0.0514459929 * b).cbrt();
    let m = (0.2119034982 * r + 0.6806995451 * g + 0.1073969566 * b).cbrt();
    let s = (0.0883024619 * r + 0.2817188376 * g + 0.6299787005 * b).cbrt();
    [
        0.2104542553 * l + 0.7936177850 * m - 0.0040720468 * s,
        1.9779984951 * l - 2.4285922050 * m + 0.4505937099 * s,
        0.0259040371 * l + 0.7827717662 * m - 0.8086757660 * s,
    ]
}

/// The palette: each colour the one farthest (in OKLab) from all before it, among vivid
/// mid-light colours (so boxes show on pavement and labels take black or white text), leaving
/// out greys (the truth) and pure reds (the misses). Computed once, deterministically.
fn palette() -> &'static [RGBColor; PALETTE_LEN] {
    static PALETTE: OnceLock<[RGBColor; PALETTE_LEN]> = OnceLock::new();
    PALETTE.get_or_init(|| {
        let mut candidates: Vec<(RGBColor, [f64; 3])> = Vec::new();
        for r in (0..=255).step_by(15) {
            for g in (0..=255).step_by(15) {
                for b in (0..=255).step_by(15) {
                    let c = RGBColor(r as u8, g as u8, b as u8);
                    let lab = oklab(c);
                    let chroma = lab[1].hypot(lab[2]);
                    let hue = lab[2].atan2(lab[1]).to_degrees();
                    let reddish = (12.0..42.0).contains(&hue) && chroma > 0.12;
                    if (0.5..=0.86).contains(&lab[0]) && chroma >= 0.09 && !reddish {
                        candidates.push((c, lab));
                    }
                }
            }
        }
        let d2 = |a: &[f64; 3], b: &[f64; 3]| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>();
        // Start from a strong blue; then farthest-point sampling.
        let seed = oklab(RGBColor(30, 120, 255));
        let first = (0..candidates.len())
            .min_by(|&i, &j| d2(&candidates[i].1, &seed).total_cmp(&d2(&candidates[j].1, &seed)))
            .expect("candidates");
        let mut nearest: Vec<f64> = candidates.iter().map(|c| d2(&c.1, &candidates[first].1)).collect();
        let mut out = [candidates[first].0; PALETTE_LEN];
        for slot in out.iter_mut().skip(1) {
            let next = (0..candidates.len())
                .max_by(|&i, &j| nearest[i].total_cmp(&nearest[j]).then(j.cmp(&i)))
                .expect("candidates");
            *slot = candidates[next].0;
            for (i, c) in candidates.iter().enumerate() {
                nearest[i] = nearest[i].min(d2(&c.1, &candidates[next].1));
            }
        }
        out
    })
}

/// A colour per track id from a 64-colour palette in which consecutive ids (and any ids
/// fewer than 64 apart) get different, clearly distinguishable colours.
pub fn id_colour(id: i64) -> RGBColor {
    palette()[id.rem_euclid(PALETTE_LEN as i64) as usize]
}

/// WCAG relative luminance of an sRGB colour, 0 (black) to 1 (white).
pub fn luminance(c: RGBColor) -> f64 {
    let lin = |u: u8| {
        let u = u as f64 / 255.0;
        if u <= 0.03928 {
            u / 12.92
        } else {
            ((u + 0.055) / 1.055).powf(2.4)
        }
    };
    0.2126 * lin(c.0) + 0.7152 * lin(c.1) + 0.0722 * lin(c.2)
}

/// Black or white, whichever has the higher WCAG contrast ratio on `fill`.
pub fn text_colour_on(fill: RGBColor) -> RGBColor {
    let l = luminance(fill);
    if (l + 0.05) / 0.05 >= 1.05 / (l + 0.05) {
        BLACK
    } else {
        WHITE
    }
}

/// A label's font: bold sans-serif at `px` pixels.
pub fn label_font(px: u32) -> TextStyle<'static> {
    ("sans-serif", px, FontStyle::Bold).into_font().color(&BLACK)
}

/// Where a `size` label goes for a box whose top-left corner is `corner` and right edge is
/// at `right`: just above the box, else (at the image's top) just inside it; moved left or
/// down so it stays inside `bounds` (x0, y0, x1, y1, exclusive ends).
pub fn label_place(corner: (i32, i32), size: (i32, i32), bounds: (i32, i32, i32, i32)) -> (i32, i32) {
    let (x0, y0, x1, y1) = bounds;
    let (w, h) = size;
    let y = if corner.1 - h >= y0 { corner.1 - h } else { corner.1 };
    (corner.0.min(x1 - w).max(x0), y.min(y1 - h).max(y0))
}

/// A label's size with its padding: the text's estimated size plus `pad` pixels each side.
pub fn label_size<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    font: &TextStyle,
    pad: (i32, i32),
) -> Option<(i32, i32)> {
    let (w, h) = area.estimate_text_size(text, font).ok()?;
    Some((w as i32 + 2 * pad.0, h as i32 + 2 * pad.1))
}

/// Draws `text` on a filled `fill` rectangle at `at` (top-left) of `size`, in the black or
/// white that contrasts with `fill`, centred. Fails only when the text cannot be drawn.
pub fn draw_label<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    font: &TextStyle,
    fill: RGBColor,
    at: (i32, i32),
    size: (i32, i32),
) -> Result<(), String> {
    let (x, y) = at;
    let (w, h) = size;
    area.draw(&Rectangle::new([(x, y), (x + w, y + h)], fill.filled()))
        .map_err(|e| format!("{e:?}"))?;
    let ink = text_colour_on(fill);
    let style = font.clone().color(&ink).pos(Pos::new(HPos::Center, VPos::Center));
    area.draw(&Text::new(text.to_string(), (x + w / 2, y + h / 2), style))
        .map_err(|e| format!("{e:?}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_take_the_text_colour_that_contrasts() {
        // Pale fills (yellow, light green, cyan) take black; dark ones white.
        for pale in [
            RGBColor(255, 230, 0),
            RGBColor(140, 240, 120),
            RGBColor(0, 230, 255),
            WHITE,
        ] {
            assert_eq!(text_colour_on(pale), BLACK, "{pale:?}");
        }
        for dark in [RGBColor(0, 0, 200), RGBColor(120, 0, 120), RGBColor(150, 40, 30), BLACK] {
            assert_eq!(text_colour_on(dark), WHITE, "{dark:?}");
        }
        // Whichever is chosen reads at WCAG's 4.5:1 or better on every palette colour.
        for id in 0..PALETTE_LEN as i64 {
            let c = id_colour(id);
            let (l, t) = (luminance(c), luminance(text_colour_on(c)));
            let ratio = (l.max(t) + 0.05) / (l.min(t) + 0.05);
            assert!(ratio >= 4.5, "id {id} {c:?}: contrast {ratio:.2}");
        }
    }

    #[test]
    fn neighbouring_ids_get_clearly_different_colours() {
        let lab = |id: i64| oklab(id_colour(id));
        let d = |a: [f64; 3], b: [f64; 3]| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt();
        // OKLab distances: 0.02 is just noticeable; neighbours are far apart.
        for id in 0..80 {
            assert!(d(lab(id), lab(id + 1)) > 0.1, "ids {id} and {}", id + 1);
        }
        // No colour repeats within the palette's length.
        for a in 0..PALETTE_LEN as i64 {
            for b in a + 1..PALETTE_LEN as i64 {
                assert!(d(lab(a), lab(b)) > 0.04, "ids {a} and {b}");
            }
        }
    }

    #[test]
    fn labels_stay_inside_the_image() {
        let bounds = (0, 0, 768, 576);
        // Room above: just above the box.
        assert_eq!(label_place((100, 200), (30, 20), bounds), (100, 180));
        // Box at the top: inside it.
        assert_eq!(label_place((100, 5), (30, 20), bounds), (100, 5));
        // Box past the right or left edge, or off the top: pulled in.
        assert_eq!(label_place((760, 200), (30, 20), bounds), (738, 180));
        assert_eq!(label_place((-12, -40), (30, 20), bounds), (0, 0));
        // Box at the bottom edge.
        assert_eq!(label_place((10, 575), (30, 20), bounds), (10, 555));
    }
}
