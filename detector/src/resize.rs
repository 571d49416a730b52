//! The pyramid's bilinear resize, as OpenCV's INTER_LINEAR_EXACT (what detectMultiScale uses):
//! pixel-centre mapping, 8-bit fixed-point weights per axis, one rounded sum. A level of a plan
//! needs only some rows, and in each row only some columns; those are computed alone, each
//! exactly as the full resize gives it.

use std::ops::Range;

use crate::hog::ImageView;

/// Bilinear resize of `src` to `dw` x `dh` into `out` (OpenCV switches to area averaging for
/// exact 2x downscaling, which the 1.05 pyramid never does).
pub fn resize_bilinear(src: &ImageView, dw: usize, dh: usize, out: &mut Vec<u8>) {
    resize_bilinear_with(src, dw, dh, out, &mut ResizeTables::default());
}

/// Per-axis source indices and weights of a resize, kept between calls.
#[derive(Default)]
pub struct ResizeTables {
    xs: Vec<(usize, usize, u32)>,
    ys: Vec<(usize, usize, u32)>,
    /// Horizontally interpolated source rows.
    top: Vec<u32>,
    bottom: Vec<u32>,
}

/// [`resize_bilinear`] with reusable tables (no allocation once warm).
pub fn resize_bilinear_with(src: &ImageView, dw: usize, dh: usize, out: &mut Vec<u8>, tables: &mut ResizeTables) {
    resize_bilinear_rows(src, dw, dh, ResizePart::all(dh), out, tables);
}

/// Which part of a resize to compute, and what is known of the source.
#[derive(Clone, Debug)]
pub struct ResizePart<'a> {
    /// Output rows.
    pub rows: Range<usize>,
    /// When given, in output row y only the columns `columns[y]`.
    pub columns: Option<&'a [Range<usize>]>,
    /// When given, [`repeated_rows`] of this same source: `repeated[y]` says whether source row
    /// y equals row y - 1. The pyramid's levels all resize one source image, so this is found
    /// once per frame instead of once per level. Otherwise each row asked is compared here.
    pub repeated: Option<&'a [bool]>,
    /// The source stands for itself with every pixel repeated this many times across and down
    /// (the detector's `--upscale`, by pixel duplication): the resize reads `src` as that larger
    /// image, without it being made. 1: `src` as it is.
    pub upscale: usize,
}

impl ResizePart<'static> {
    /// Every pixel of a `dh`-row output.
    pub fn all(dh: usize) -> Self {
        ResizePart {
            rows: 0..dh,
            columns: None,
            repeated: None,
            upscale: 1,
        }
    }
}

/// Per source row, whether it equals the row above it (an image upscaled by pixel duplication
/// has every other row repeated), into `out`.
pub fn repeated_rows(src: &ImageView, out: &mut Vec<bool>) {
    let row = src.width * src.channels;
    out.clear();
    out.extend((0..src.height).map(|y| y > 0 && src.data[y * row..][..row] == src.data[(y - 1) * row..][..row]));
}

/// A horizontally interpolated source row held for the next output row: which row, and which
/// output columns of it are computed.
#[derive(Clone, Copy, PartialEq)]
struct Held {
    row: usize,
    columns: (usize, usize),
}

impl Held {
    const NONE: Held = Held {
        row: usize::MAX,
        columns: (0, 0),
    };

    fn covers(&self, row: usize, want: (usize, usize)) -> bool {
        self.row == row && self.columns.0 <= want.0 && want.1 <= self.columns.1
    }
}

/// [`resize_bilinear_with`] for the [`ResizePart`] `part` only (`out` has the whole image's size;
/// other pixels are left as they were): each pixel is exactly what the full resize gives it.
/// Compiled for AVX-512, AVX2 and SSE4.1 and chosen at run time.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512bw+avx512vl+avx512dq+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
pub fn resize_bilinear_rows(
    src: &ImageView,
    dw: usize,
    dh: usize,
    part: ResizePart,
    out: &mut Vec<u8>,
    tables: &mut ResizeTables,
) {
    let ResizePart {
        rows,
        columns,
        repeated,
        upscale,
    } = part;
    let k = upscale.max(1);
    debug_assert!(
        repeated.is_none_or(|r| r.len() == src.height),
        "repeated rows of another image"
    );
    let cn = src.channels;
    out.resize(dw * dh * cn, 0);
    // (first index, second index, weight of the second in 1/256).
    let table = |len: usize, dlen: usize, t: &mut Vec<(usize, usize, u32)>| {
        t.clear();
        t.extend((0..dlen).map(|d| {
            // Exact rational coordinate ((2d + 1) len - dlen) / (2 dlen).
            let num = (2 * d as i64 + 1) * len as i64 - dlen as i64;
            let den = 2 * dlen as i64;
            let i = num.div_euclid(den);
            if i < 0 {
                return (0, 0, 0);
            }
            let i = i as usize;
            if i >= len - 1 {
                return (len - 1, len - 1, 0);
            }
            let frac = num.rem_euclid(den) as f64 / den as f64;
            (i, i + 1, (frac * 256.0).round() as u32)
        }));
    };
    table(src.width * k, dw, &mut tables.xs);
    table(src.height * k, dh, &mut tables.ys);
    if k > 1 {
        // Pixel i of the repeated image is pixel i / k of `src`. Two taps on one pixel mix it
        // with itself, which weight 0 does too; horizontally that keeps the second tap the next
        // pixel, so the vector passes take it.
        for t in &mut tables.xs {
            let (i0, i1) = (t.0 / k, t.1 / k);
            *t = if i0 == i1 {
                (i0, (i0 + 1).min(src.width - 1), 0)
            } else {
                (i0, i1, t.2)
            };
        }
        for t in &mut tables.ys {
            *t = (t.0 / k, t.1 / k, t.2);
        }
    }
    let (xs, ys) = (&tables.xs, &tables.ys);
    let row = src.width * cn;
    let line = dw * cn;
    // Horizontal pass of output columns `cols` of a source row (kept for the next output row,
    // which usually needs it again), then the vertical blend of two such rows: the same sums as
    // one 2x2 formula. a (256 - w) + b w = 256 a + (b - a) w: exact in wrapping u32
    // arithmetic, one multiply.
    let hpass = |y: usize, (c0, c1): (usize, usize), out: &mut Vec<u32>| {
        out.resize(line, 0);
        let r = &src.data[y * row..][..row];
        if cn == 3 {
            hpass_rgb(r, &xs[c0..c1], &mut out[c0 * 3..]);
        } else {
            for (x, &(x0, x1, wx)) in xs.iter().enumerate().take(c1).skip(c0) {
                for c in 0..cn {
                    out[x * cn + c] = mix(r[x0 * cn + c], r[x1 * cn + c], wx);
                }
            }
        }
    };
    let (mut top, mut bottom) = (std::mem::take(&mut tables.top), std::mem::take(&mut tables.bottom));
    let (mut held_top, mut held_bottom) = (Held::NONE, Held::NONE);
    // Makes `buf` (holding `held`) hold output columns `want` of source row `y`: kept when it
    // does, widened to both when it holds other columns of the same row.
    let ensure = |held: &mut Held, buf: &mut Vec<u32>, y: usize, want: (usize, usize)| {
        if held.covers(y, want) {
            return;
        }
        let cols = if held.row == y {
            (held.columns.0.min(want.0), held.columns.1.max(want.1))
        } else {
            want
        };
        hpass(y, cols, buf);
        *held = Held { row: y, columns: cols };
    };
    // A source row equal to the one above it (an image upscaled by pixel duplication; the
    // detector's --upscale is read through `upscale` instead, which maps both taps to one row)
    // stands for it: its horizontal pass is the same, so it is computed once, and an output row
    // between two equal rows is that row's pass.
    // The last two answers are kept: consecutive output rows ask about the same source rows.
    let mut answers = [(usize::MAX, 0); 2];
    let mut same_as = |y: usize| {
        if let Some(&(_, a)) = answers.iter().find(|(q, _)| *q == y) {
            return a;
        }
        let same = match repeated {
            Some(r) => y > 0 && r[y],
            None => y > 0 && src.data[y * row..][..row] == src.data[(y - 1) * row..][..row],
        };
        let a = if same { y - 1 } else { y };
        answers = [answers[1], (y, a)];
        a
    };
    let rows = rows.start.min(dh)..rows.end.min(dh);
    for (y, &(y0, y1, wy)) in ys.iter().enumerate().skip(rows.start).take(rows.len()) {
        let want = match columns {
            Some(c) => c.get(y).map_or((0, 0), |c| (c.start.min(dw), c.end.min(dw))),
            None => (0, dw),
        };
        if want.0 >= want.1 {
            continue;
        }
        let (y0, y1) = (same_as(y0), if y1 == y0 { y0 } else { same_as(y1) });
        if held_top.row != y0 && held_bottom.row == y0 {
            std::mem::swap(&mut top, &mut bottom);
            std::mem::swap(&mut held_top, &mut held_bottom);
        }
        ensure(&mut held_top, &mut top, y0, want);
        let span = want.0 * cn..want.1 * cn;
        let dst = &mut out[y * line..][span.clone()];
        if y1 == y0 {
            blend_rows(dst, &top[span.clone()], &top[span], wy);
            continue;
        }
        ensure(&mut held_bottom, &mut bottom, y1, want);
        blend_rows(dst, &top[span.clone()], &bottom[span], wy);
    }
    (tables.top, tables.bottom) = (top, bottom);
}

/// `a 256 + (b - a) w` in wrapping u32 arithmetic: `a (256 - w) + b w`, one multiply.
#[inline(always)]
fn mix(a: u8, b: u8, w: u32) -> u32 {
    ((a as u32) << 8).wrapping_add((b as u32).wrapping_sub(a as u32).wrapping_mul(w))
}

/// The horizontal pass of an RGB row: output pixel i (into `out[3 i..3 i + 3]`) mixes source
/// pixels `xs[i].0` and `xs[i].1` with weight `xs[i].2`. `out` may run on past the last pixel
/// (the SSE4.1 path writes one value beyond a pixel, which the next pixel overwrites; it stays
/// scalar where that value would fall outside `out`).
fn hpass_rgb(r: &[u8], xs: &[(usize, usize, u32)], out: &mut [u32]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("sse4.1") {
        // SAFETY: SSE4.1 is available.
        unsafe { hpass_rgb_sse41(r, xs, out) };
        return;
    }
    for (o, &(x0, x1, wx)) in out.chunks_exact_mut(3).zip(xs) {
        rgb_pixel(r, x0, x1, wx, o);
    }
}

/// One output pixel of [`hpass_rgb`], scalar.
#[inline(always)]
fn rgb_pixel(r: &[u8], x0: usize, x1: usize, wx: u32, o: &mut [u32]) {
    // x1 is x0 + 1, or x0 at the right edge (where the weight of the second is 0).
    let (p, q) = (&r[x0 * 3..x0 * 3 + 3], &r[x1 * 3..x1 * 3 + 3]);
    o[0] = mix(p[0], q[0], wx);
    o[1] = mix(p[1], q[1], wx);
    o[2] = mix(p[2], q[2], wx);
}

/// [`hpass_rgb`] with SSE4.1: the two neighbouring source pixels are one 8-byte load, widened
/// to 32-bit lanes; the same integer arithmetic as [`mix`], so the same values.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "sse4.1")]
unsafe fn hpass_rgb_sse41(r: &[u8], xs: &[(usize, usize, u32)], out: &mut [u32]) {
    use std::arch::x86_64::*;
    for (i, &(x0, x1, wx)) in xs.iter().enumerate() {
        if x1 == x0 + 1 && x0 * 3 + 8 <= r.len() && i * 3 + 4 <= out.len() {
            // SAFETY: bytes x0 * 3 .. x0 * 3 + 8 lie in `r` and values 3 i .. 3 i + 4 in `out`
            // (both checked just above); unaligned loads and stores.
            unsafe {
                let v = _mm_loadl_epi64(r.as_ptr().add(x0 * 3).cast());
                let p = _mm_cvtepu8_epi32(v);
                let q = _mm_cvtepu8_epi32(_mm_srli_si128::<3>(v));
                let mixed = _mm_add_epi32(
                    _mm_slli_epi32::<8>(p),
                    _mm_mullo_epi32(_mm_sub_epi32(q, p), _mm_set1_epi32(wx as i32)),
                );
                _mm_storeu_si128(out.as_mut_ptr().add(i * 3).cast(), mixed);
            }
        } else {
            rgb_pixel(r, x0, x1, wx, &mut out[i * 3..i * 3 + 3]);
        }
    }
}

/// The vertical step of the resize: `(top (256 - wy) + bottom wy + 2^15) >> 16`, compiled for
/// AVX-512, AVX2 and SSE4.1 (32-bit multiplies) and chosen at run time.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512bw+avx512vl+avx2", "x86_64+avx2", "x86_64+sse4.1"))]
fn blend_rows(dst: &mut [u8], top: &[u32], bottom: &[u32], wy: u32) {
    let (cy0, cy1) = (256 - wy, wy);
    for ((d, &t), &b) in dst.iter_mut().zip(top).zip(bottom) {
        *d = ((t * cy0 + b * cy1 + (1 << 15)) >> 16).min(255) as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sse41_horizontal_pass_equals_the_scalar_one_to_the_bit() {
        if !std::is_x86_feature_detected!("sse4.1") {
            return;
        }
        let mut state = 11u32;
        let mut next = || {
            state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
            state >> 8
        };
        for width in [1usize, 2, 3, 5, 17, 64] {
            let row: Vec<u8> = (0..width * 3).map(|_| next() as u8).collect();
            // Every source pixel with its right neighbour, the right edge (x1 = x0), any weight.
            let xs: Vec<(usize, usize, u32)> = (0..3 * width)
                .map(|_| {
                    let x0 = next() as usize % width;
                    (x0, (x0 + 1).min(width - 1), next() % 257)
                })
                .collect();
            for spare in [0, 1, 3] {
                let mut fast = vec![7u32; xs.len() * 3 + spare];
                let mut slow = fast.clone();
                // SAFETY: SSE4.1 is available (checked above).
                unsafe { hpass_rgb_sse41(&row, &xs, &mut fast) };
                for (o, &(x0, x1, w)) in slow.chunks_exact_mut(3).zip(&xs) {
                    rgb_pixel(&row, x0, x1, w, o);
                }
                assert_eq!(
                    fast[..xs.len() * 3],
                    slow[..xs.len() * 3],
                    "width {width}, spare {spare}"
                );
            }
        }
    }

    /// OpenCV's INTER_LINEAR as one 2x2 formula per output value (the reference the row-wise
    /// resize must equal).
    fn resize_reference(src: &ImageView, dw: usize, dh: usize) -> Vec<u8> {
        let coord = |d: usize, len: usize, dlen: usize| {
            let num = (2 * d as i64 + 1) * len as i64 - dlen as i64;
            let den = 2 * dlen as i64;
            let i = num.div_euclid(den);
            if i < 0 {
                (0, 0, 0)
            } else if i as usize >= len - 1 {
                (len - 1, len - 1, 0)
            } else {
                let w = (num.rem_euclid(den) as f64 / den as f64 * 256.0).round() as u32;
                (i as usize, i as usize + 1, w)
            }
        };
        let cn = src.channels;
        let at = |x: usize, y: usize, c: usize| src.data[(y * src.width + x) * cn + c] as u32;
        let mut out = vec![0u8; dw * dh * cn];
        for y in 0..dh {
            let (y0, y1, wy) = coord(y, src.height, dh);
            for x in 0..dw {
                let (x0, x1, wx) = coord(x, src.width, dw);
                for c in 0..cn {
                    let top = at(x0, y0, c) * (256 - wx) + at(x1, y0, c) * wx;
                    let bottom = at(x0, y1, c) * (256 - wx) + at(x1, y1, c) * wx;
                    out[(y * dw + x) * cn + c] = ((top * (256 - wy) + bottom * wy + (1 << 15)) >> 16).min(255) as u8;
                }
            }
        }
        out
    }

    /// An RGB image `w` x `h` with every pixel repeated `k` times across and down.
    fn duplicated(rgb: &[u8], w: usize, h: usize, k: usize) -> Vec<u8> {
        (0..k * k * w * h)
            .flat_map(|p| {
                let (x, y) = (p % (k * w) / k, p / (k * w) / k);
                rgb[(y * w + x) * 3..][..3].to_vec()
            })
            .collect()
    }

    #[test]
    fn resizing_an_image_with_repeated_rows_equals_the_two_by_two_formula() {
        // A 23x17 RGB image, and the same with every row and column doubled (--upscale 2), whose
        // repeated rows the resize passes horizontally only once.
        let (w, h) = (23usize, 17usize);
        let small: Vec<u8> = (0..w * h * 3).map(|i| ((i * 37 + i / 7 * 11) % 256) as u8).collect();
        let doubled = duplicated(&small, w, h, 2);
        for (data, sw, sh) in [(&small, w, h), (&doubled, 2 * w, 2 * h)] {
            let src = ImageView {
                width: sw,
                height: sh,
                channels: 3,
                data,
            };
            let mut repeated = Vec::new();
            repeated_rows(&src, &mut repeated);
            assert_eq!(repeated.iter().filter(|r| **r).count(), sh - h, "{sw}x{sh}");
            for (dw, dh) in [(sw * 20 / 21, sh * 20 / 21), (sw * 2 / 3, sh * 2 / 3), (sw / 2, sh / 2)] {
                let mut ours = Vec::new();
                resize_bilinear(&src, dw, dh, &mut ours);
                assert_eq!(ours, resize_reference(&src, dw, dh), "{sw}x{sh} -> {dw}x{dh}");
                // The same with the repeated rows found beforehand.
                let mut known = Vec::new();
                let part = ResizePart {
                    repeated: Some(&repeated),
                    ..ResizePart::all(dh)
                };
                resize_bilinear_rows(&src, dw, dh, part, &mut known, &mut ResizeTables::default());
                assert_eq!(known, ours, "{sw}x{sh} -> {dw}x{dh}, repeated rows given");
                // The flags are what it goes by: saying every row repeats the first gives
                // another image.
                let wrong: Vec<bool> = (0..sh).map(|y| y > 0).collect();
                let part = ResizePart {
                    repeated: Some(&wrong),
                    ..ResizePart::all(dh)
                };
                let mut told = Vec::new();
                resize_bilinear_rows(&src, dw, dh, part, &mut told, &mut ResizeTables::default());
                assert_ne!(told, ours, "{sw}x{sh} -> {dw}x{dh}: the flags were not read");
            }
        }
    }

    #[test]
    fn resizing_as_if_upscaled_equals_resizing_the_upscaled_image() {
        // Odd sizes, and factors 2 and 3, to every size the pyramid asks of a 2x or 3x frame:
        // the upscaled image itself, larger than the source, smaller than it.
        let (w, h) = (23usize, 17usize);
        let small: Vec<u8> = (0..w * h * 3).map(|i| ((i * 37 + i / 7 * 11) % 256) as u8).collect();
        let src = ImageView {
            width: w,
            height: h,
            channels: 3,
            data: &small,
        };
        let mut repeated = Vec::new();
        repeated_rows(&src, &mut repeated);
        for k in [2usize, 3] {
            let big = duplicated(&small, w, h, k);
            let big = ImageView {
                width: k * w,
                height: k * h,
                channels: 3,
                data: &big,
            };
            let (bw, bh) = (k * w, k * h);
            for (dw, dh) in [
                (bw, bh),
                (bw * 20 / 21, bh * 20 / 21),
                (bw * 2 / 3, bh * 2 / 3),
                (w - 1, h + 1),
                (bw / 5, bh / 5),
            ] {
                let mut made = Vec::new();
                resize_bilinear(&big, dw, dh, &mut made);
                let mut virtual_ = Vec::new();
                let part = ResizePart {
                    repeated: Some(&repeated),
                    upscale: k,
                    ..ResizePart::all(dh)
                };
                resize_bilinear_rows(&src, dw, dh, part, &mut virtual_, &mut ResizeTables::default());
                assert_eq!(virtual_, made, "{k}x -> {dw}x{dh}");
            }
        }
    }

    #[test]
    fn resizing_some_columns_of_some_rows_equals_the_full_resize_there() {
        let (w, h) = (41usize, 29usize);
        let data: Vec<u8> = (0..w * h * 3).map(|i| ((i * 53 + i / 5 * 7) % 256) as u8).collect();
        let src = ImageView {
            width: w,
            height: h,
            channels: 3,
            data: &data,
        };
        let (dw, dh) = (w * 20 / 21, h * 20 / 21);
        let mut full = Vec::new();
        resize_bilinear(&src, dw, dh, &mut full);
        // Ranges that grow, shrink, jump and vanish from row to row.
        let columns: Vec<Range<usize>> = (0..dh)
            .map(|y| match y % 5 {
                0 => 0..dw,
                1 => 3..9,
                2 => 5..dw - 2,
                3 => 0..0,
                _ => dw - 4..dw + 10,
            })
            .collect();
        let rows = 2..dh - 3;
        let mut part = vec![7u8; dw * dh * 3];
        resize_bilinear_rows(
            &src,
            dw,
            dh,
            ResizePart {
                rows: rows.clone(),
                columns: Some(&columns),
                repeated: None,
                upscale: 1,
            },
            &mut part,
            &mut ResizeTables::default(),
        );
        for (y, cols) in columns.iter().enumerate() {
            for x in 0..dw {
                let computed = rows.contains(&y) && cols.contains(&x);
                for c in 0..3 {
                    let i = (y * dw + x) * 3 + c;
                    assert_eq!(part[i], if computed { full[i] } else { 7 }, "pixel {x},{y}");
                }
            }
        }
    }
}
