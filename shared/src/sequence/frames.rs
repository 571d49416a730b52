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
    let reader = ImageReader::open(path).map_err(|source| io_error(path, source))?;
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

/// Whether the file starts as a JPEG does (SOI and a marker).
fn is_jpeg(path: &Path) -> Result<bool, FrameError> {
    let mut head = [0u8; 3];
    let mut file = std::fs::File::open(path).map_err(|source| io_error(path, source))?;
    let n = std::io::Read::read(&mut file, &mut head).map_err(|source| io_error(path, source))?;
    Ok(n == 3 && head == [0xFF, 0xD8, 0xFF])
}

fn io_error(path: &Path, source: std::io::Error) -> FrameError {
    match source.kind() {
        std::io::ErrorKind::NotFound => FrameError::Missing { path: path.into() },
        _ => FrameError::Io {
            path: path.into(),
            source,
        },
    }
}

fn check_size(
    path: &Path,
    (w, h): (u32, u32),
    (width, height): (u32, u32),
    available: usize,
) -> Result<usize, FrameError> {
    if (w, h) != (width, height) {
        return Err(FrameError::WrongSize {
            path: path.into(),
            width,
            height,
            found_width: w,
            found_height: h,
        });
    }
    let needed = w as usize * h as usize * 3;
    if available < needed {
        return Err(FrameError::BufferTooSmall {
            path: path.into(),
            needed,
            available,
        });
    }
    Ok(needed)
}

/// A JPEG decoded in strict mode: a truncated file or entropy-coded data that does not parse
/// is an error, where the lenient default fills the rest with grey and says nothing.
fn decode_jpeg_into(path: &Path, width: u32, height: u32, out: &mut [u8]) -> Result<FrameInfo, FrameError> {
    use zune_core::{colorspace::ColorSpace, options::DecoderOptions};
    let file = std::fs::File::open(path).map_err(|source| io_error(path, source))?;
    let options = DecoderOptions::default()
        .jpeg_set_out_colorspace(ColorSpace::RGB)
        .set_strict_mode(true);
    let mut decoder = zune_jpeg::JpegDecoder::new_with_options(BufReader::new(file), options);
    let jpeg_error = |e: zune_jpeg::errors::DecodeErrors| FrameError::Decode {
        path: path.into(),
        message: format!("JPEG: {e:?}").replace('"', ""),
    };
    decoder.decode_headers().map_err(jpeg_error)?;
    let (w, h) = decoder.dimensions().ok_or_else(|| FrameError::Decode {
        path: path.into(),
        message: "JPEG without dimensions".into(),
    })?;
    let needed = check_size(path, (w as u32, h as u32), (width, height), out.len())?;
    decoder.decode_into(&mut out[..needed]).map_err(jpeg_error)?;
    Ok(FrameInfo {
        width,
        height,
        bytes: needed,
    })
}

/// Decodes the image at `path` into `out` as packed RGB8. The image must be
/// `width x height` and `out` at least `width * height * 3` bytes; 8-bit grey images are
/// expanded to RGB in place. No other buffer is allocated for the pixels. A JPEG that does
/// not decode cleanly (truncated, scribbled) is an error, never a partly grey frame.
pub fn decode_frame_into(path: &Path, width: u32, height: u32, out: &mut [u8]) -> Result<FrameInfo, FrameError> {
    if is_jpeg(path)? {
        return decode_jpeg_into(path, width, height, out);
    }
    let decoder = open(path)?.into_decoder().map_err(|e| decode_error(path, e))?;
    let (w, h) = decoder.dimensions();
    let needed = check_size(path, (w, h), (width, height), out.len())?;
    let pixels = needed / 3;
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

    /// A camera-like picture (texture and edges), so its entropy-coded data is long.
    fn textured(w: u32, h: u32) -> RgbImage {
        RgbImage::from_fn(w, h, |x, y| {
            let v = ((x * 31 + y * 17) ^ (x * y)) % 251;
            image::Rgb([v as u8, (v * 3 % 256) as u8, (255 - v) as u8])
        })
    }

    #[test]
    fn jpeg_decodes_as_the_image_crate_decodes_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("000001.jpg");
        textured(64, 48).save(&path).unwrap();
        let expected = image::open(&path).unwrap().to_rgb8();
        let mut buf = vec![7u8; 64 * 48 * 3];
        decode_frame_into(&path, 64, 48, &mut buf).unwrap();
        assert_eq!(buf, expected.as_raw().as_slice());
        // Grey JPEGs come out as RGB too.
        let grey = dir.path().join("g.jpg");
        image::DynamicImage::ImageRgb8(textured(16, 8))
            .to_luma8()
            .save(&grey)
            .unwrap();
        let expected = image::open(&grey).unwrap().to_rgb8();
        let mut buf = vec![0u8; 16 * 8 * 3];
        decode_frame_into(&grey, 16, 8, &mut buf).unwrap();
        assert_eq!(buf, expected.as_raw().as_slice());
    }

    #[test]
    fn a_truncated_or_scribbled_jpeg_is_an_error_not_a_grey_frame() {
        let dir = tempfile::tempdir().unwrap();
        let good = dir.path().join("good.jpg");
        textured(320, 240).save(&good).unwrap();
        let bytes = std::fs::read(&good).unwrap();
        let mut buf = vec![0u8; 320 * 240 * 3];
        // The image crate's lenient decoder accepts both damaged files without a word.
        let truncated = dir.path().join("truncated.jpg");
        std::fs::write(&truncated, &bytes[..bytes.len() * 6 / 10]).unwrap();
        assert!(image::open(&truncated).is_ok());
        let mut scribbled = bytes.clone();
        let mut x = 12345u32;
        for b in &mut scribbled[bytes.len() / 2..bytes.len() / 2 + 400] {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
            *b = (x >> 16) as u8;
        }
        let scribbled_path = dir.path().join("scribbled.jpg");
        std::fs::write(&scribbled_path, &scribbled).unwrap();
        for path in [&truncated, &scribbled_path] {
            let e = decode_frame_into(path, 320, 240, &mut buf).unwrap_err();
            assert!(matches!(e, FrameError::Decode { .. }), "{e}");
            assert!(e.to_string().starts_with(&path.display().to_string()), "{e}");
            assert!(e.to_string().contains("JPEG"), "{e}");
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
