//! Image folders: the frames of a view, in name order, with their frame numbers.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use crowdtrack_shared::sequence::{FrameError, decode_frame_into, frame_dimensions};

/// One image file and its frame number (the digits of its name, e.g. `000042.jpg` is 42; files
/// without digits are numbered by position from 1).
pub struct FrameFile {
    pub frame: u32,
    pub path: PathBuf,
}

/// The JPEG and PNG files of `dir`, sorted by name.
pub fn list(dir: &Path) -> anyhow::Result<Vec<FrameFile>> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading the frame folder {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "jpg" | "jpeg" | "png"))
        })
        .collect();
    paths.sort();
    if paths.is_empty() {
        bail!("{}: no .jpg or .png frames", dir.display());
    }
    Ok(paths
        .into_iter()
        .enumerate()
        .map(|(k, path)| {
            let digits: String = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("")
                .chars()
                .filter(char::is_ascii_digit)
                .collect();
            let frame = digits.parse().unwrap_or(k as u32 + 1);
            FrameFile { frame, path }
        })
        .collect())
}

/// An RGB frame, rows packed.
#[derive(Default)]
pub struct Rgb {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

/// Decodes `path` to RGB; the error names the file.
pub fn load(path: &Path) -> anyhow::Result<Rgb> {
    let mut rgb = Rgb::default();
    load_into(path, &mut rgb)?;
    Ok(rgb)
}

/// Decodes `path` into `rgb` (its buffer reused), strictly: a truncated or corrupt JPEG is an
/// error naming the file, not a frame filled with grey. Images in other pixel formats (RGBA,
/// 16-bit PNGs) are converted to 8-bit RGB.
pub fn load_into(path: &Path, rgb: &mut Rgb) -> anyhow::Result<()> {
    let (w, h) = frame_dimensions(path)?;
    rgb.width = w as usize;
    rgb.height = h as usize;
    rgb.data.resize(rgb.width * rgb.height * 3, 0);
    match decode_frame_into(path, w, h, &mut rgb.data) {
        Err(FrameError::UnsupportedPixels { .. }) => {
            let img = image::open(path)
                .with_context(|| format!("{}: cannot decode image", path.display()))?
                .to_rgb8();
            rgb.data.copy_from_slice(img.as_raw());
            Ok(())
        }
        other => other.map(|_| ()).map_err(Into::into),
    }
}

/// Pixel duplication of an RGB image into `out` (resized as needed): OpenCV's INTER_NEAREST at
/// an integer factor, the one upscale both sides reproduce bit for bit.
pub fn upscale_into(src: &[u8], w: usize, h: usize, k: usize, out: &mut Rgb) {
    let k = k.max(1);
    out.width = w * k;
    out.height = h * k;
    out.data.resize(out.width * out.height * 3, 0);
    if k == 1 {
        out.data.copy_from_slice(&src[..w * h * 3]);
        return;
    }
    let row = out.width * 3;
    for y in 0..h {
        let dst = &mut out.data[y * k * row..][..row];
        for x in 0..w {
            for d in 0..k {
                dst[(x * k + d) * 3..][..3].copy_from_slice(&src[(y * w + x) * 3..][..3]);
            }
        }
        for d in 1..k {
            out.data.copy_within(y * k * row..(y * k + 1) * row, (y * k + d) * row);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rgba_and_16_bit_pngs_load_as_rgb() {
        let dir = tempfile::tempdir().unwrap();
        let rgba = image::RgbaImage::from_fn(6, 4, |x, y| image::Rgba([x as u8 * 40, y as u8 * 60, 7, 128]));
        let p = dir.path().join("rgba.png");
        rgba.save(&p).unwrap();
        let got = load(&p).unwrap();
        assert_eq!((got.width, got.height), (6, 4));
        assert_eq!(&got.data[..6], &[0, 0, 7, 40, 0, 7]);
        let deep = image::ImageBuffer::<image::Rgb<u16>, Vec<u16>>::from_pixel(3, 2, image::Rgb([65535, 0, 32896]));
        let p = dir.path().join("deep.png");
        deep.save(&p).unwrap();
        assert_eq!(load(&p).unwrap().data, [255, 0, 128].repeat(6));
    }
}
