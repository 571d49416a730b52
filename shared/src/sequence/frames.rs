//! Frames read from a view's folder (JPEG or PNG) and decoded straight into a buffer the
//! caller owns, so a launcher can decode into shared memory with no intermediate copy.

use std::io::BufReader;
use std::path::{Path, PathBuf};

use image::{ColorType, ImageDecoder, ImageReader};
use thiserror::Error;

/// What was decoded: always packed 8-bit RGB, row-major, no padding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameInfo {
    pub width: u32,
    pub height: u32,
    /// Bytes written to the caller's buffer: `width * height * 3`.
    pub bytes: usize,
}

/// Why a frame could not be decoded; every variant names the file.
#[derive(Debug, Error)]
pub enum FrameError {
    #[error("{path}: frame is missing")]
    Missing { path: PathBuf },
    #[error("{path}: cannot read frame")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: corrupt or unsupported image: {message}")]
    Decode { path: PathBuf, message: String },
    #[error("{path}: frame is {found_width}x{found_height}, expected {width}x{height}")]
    WrongSize {
        path: PathBuf,
        width: u32,
        height: u32,
        found_width: u32,
        found_height: u32,
    },
    #[error("{path}: needs a {needed}-byte buffer, got {available}")]
    BufferTooSmall {
        path: PathBuf,
        needed: usize,
        available: usize,
    },
    #[error("{path}: pixel format {color:?} is not supported (use 8-bit RGB or grey)")]
    UnsupportedPixels { path: PathBuf, color: ColorType },
}

fn open(path: &Path) -> Result<ImageReader<BufReader<std::fs::File>>, FrameError> {
    let reader = ImageReader::open(path).map_err(|source| match source.kind() {
        std::io::ErrorKind::NotFound => FrameError::Missing { path: path.into() },
        _ => FrameError::Io {
            path: path.into(),
            source,
        },
    })?;
    reader.with_guessed_format().map_err(|source| FrameError::Io {
        path: path.into(),
        source,
    })
}

fn decode_error(path: &Path, e: image::ImageError) -> FrameError {
    FrameError::Decode {
        path: path.into(),
        message: e.to_string(),
    }
}

/// Width and height of the image at `path`, read from its header without decoding pixels.
pub fn frame_dimensions(path: &Path) -> Result<(u32, u32), FrameError> {
    open(path)?.into_dimensions().map_err(|e| decode_error(path, e))
}

/// Decodes the image at `path` into `out` as packed RGB8. The image must be
/// `width x height` and `out` at least `width * height * 3` bytes; 8-bit grey images are
/// expanded to RGB in place. No other buffer is allocated for the pixels.
pub fn decode_frame_into(path: &Path, width: u32, height: u32, out: &mut [u8]) -> Result<FrameInfo, FrameError> {
    let decoder = open(path)?.into_decoder().map_err(|e| decode_error(path, e))?;
    let (w, h) = decoder.dimensions();
    if (w, h) != (width, height) {
        return Err(FrameError::WrongSize {
            path: path.into(),
            width,
            height,
            found_width: w,
            found_height: h,
        });
    }
    let pixels = w as usize * h as usize;
    let needed = pixels * 3;
    if out.len() < needed {
        return Err(FrameError::BufferTooSmall {
            path: path.into(),
            needed,
            available: out.len(),
        });
    }
    match decoder.color_type() {
        ColorType::Rgb8 => decoder
            .read_image(&mut out[..needed])
            .map_err(|e| decode_error(path, e))?,
        ColorType::L8 => {
            decoder
                .read_image(&mut out[..pixels])
                .map_err(|e| decode_error(path, e))?;
            // Expand from the back so no grey value is overwritten before it is read.
            for i in (0..pixels).rev() {
                let g = out[i];
                out[3 * i..3 * i + 3].fill(g);
            }
        }
        color => {
            return Err(FrameError::UnsupportedPixels {
                path: path.into(),
                color,
            });
        }
    }
    Ok(FrameInfo {
        width: w,
        height: h,
        bytes: needed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{GrayImage, RgbImage};

    fn gradient(w: u32, h: u32) -> RgbImage {
        RgbImage::from_fn(w, h, |x, y| {
            image::Rgb([(x * 7) as u8, (y * 5) as u8, ((x + y) * 3) as u8])
        })
    }

    #[test]
    fn png_decodes_exactly_into_the_callers_buffer() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("000001.png");
        let img = gradient(32, 24);
        img.save(&path).unwrap();
        assert_eq!(frame_dimensions(&path).unwrap(), (32, 24));
        let mut buf = vec![0u8; 32 * 24 * 3 + 10];
        let info = decode_frame_into(&path, 32, 24, &mut buf).unwrap();
        assert_eq!(info.bytes, 32 * 24 * 3);
        assert_eq!(&buf[..info.bytes], img.as_raw().as_slice());
        assert!(buf[info.bytes..].iter().all(|&b| b == 0));
    }

    #[test]
    fn grey_images_expand_to_rgb() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("g.png");
        let grey = GrayImage::from_fn(5, 4, |x, y| image::Luma([(10 * x + y) as u8]));
        grey.save(&path).unwrap();
        let mut buf = vec![0u8; 5 * 4 * 3];
        decode_frame_into(&path, 5, 4, &mut buf).unwrap();
        for (i, g) in grey.as_raw().iter().enumerate() {
            assert_eq!(&buf[3 * i..3 * i + 3], &[*g, *g, *g]);
        }
    }

    #[test]
    fn bad_frames_are_clear_errors() {
        let dir = tempfile::tempdir().unwrap();
        let mut buf = vec![0u8; 32 * 24 * 3];
        let missing = dir.path().join("000009.jpg");
        assert!(matches!(
            decode_frame_into(&missing, 32, 24, &mut buf),
            Err(FrameError::Missing { .. })
        ));

        let good = dir.path().join("a.jpg");
        gradient(32, 24).save(&good).unwrap();
        let bytes = std::fs::read(&good).unwrap();
        let truncated = dir.path().join("t.jpg");
        std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
        let e = decode_frame_into(&truncated, 32, 24, &mut buf).unwrap_err();
        assert!(matches!(e, FrameError::Decode { .. }), "{e}");
        assert!(e.to_string().starts_with(&truncated.display().to_string()));

        let garbage = dir.path().join("g.jpg");
        std::fs::write(&garbage, b"not an image at all").unwrap();
        assert!(matches!(
            decode_frame_into(&garbage, 32, 24, &mut buf),
            Err(FrameError::Decode { .. })
        ));

        let e = decode_frame_into(&good, 64, 48, &mut buf).unwrap_err();
        assert!(e.to_string().ends_with("frame is 32x24, expected 64x48"), "{e}");
        let e = decode_frame_into(&good, 32, 24, &mut buf[..100]).unwrap_err();
        assert!(matches!(
            e,
            FrameError::BufferTooSmall {
                needed: 2304,
                available: 100,
                ..
            }
        ));
    }
}
