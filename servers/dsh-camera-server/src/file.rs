//! Image files as a source: binary PPM (P6) and PGM (P5) with comments and any maxval, and PNG
//! (any colour type and depth, through the `png` crate), decoded once to RGB and then served on
//! every request.
use std::fmt;
use std::io::{self, Cursor};
use std::path::Path;

use crate::source::Frame;

/// Largest file accepted (a 4096 × 4096 16-bit PPM and a little).
const MAX_FILE: u64 = 4096 * 4096 * 6 + 1024;
/// Largest side accepted.
const MAX_SIDE: usize = 4096;

/// Why an image file could not be used.
#[derive(Debug)]
pub enum ImageError {
    Io(io::Error),
    Format(String),
}

impl fmt::Display for ImageError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ImageError::Io(e) => write!(f, "{e}"),
            ImageError::Format(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for ImageError {}

fn bad(what: impl Into<String>) -> ImageError {
    ImageError::Format(what.into())
}

/// Loads a PPM, PGM or PNG file (by its magic bytes, not its name).
pub fn load(path: &Path) -> Result<Frame, ImageError> {
    let len = std::fs::metadata(path).map_err(ImageError::Io)?.len();
    if len > MAX_FILE {
        return Err(bad(format!("{}: file too large", path.display())));
    }
    let bytes = std::fs::read(path).map_err(ImageError::Io)?;
    decode(&bytes).map_err(|e| match e {
        ImageError::Format(m) => bad(format!("{}: {m}", path.display())),
        other => other,
    })
}

/// Decodes PPM, PGM or PNG bytes.
pub fn decode(bytes: &[u8]) -> Result<Frame, ImageError> {
    match bytes {
        [b'P', b'6', ..] | [b'P', b'5', ..] => decode_pnm(bytes),
        [0x89, b'P', b'N', b'G', ..] => decode_png(bytes),
        _ => Err(bad("not a binary PPM/PGM or PNG image")),
    }
}

fn checked_size(width: usize, height: usize) -> Result<(), ImageError> {
    if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
        return Err(bad(format!("image size {width}x{height} out of range")));
    }
    Ok(())
}

/// The next whitespace-separated header token, skipping `#` comments.
fn token<'a>(bytes: &'a [u8], at: &mut usize) -> Result<&'a [u8], ImageError> {
    loop {
        while bytes.get(*at).is_some_and(|b| b.is_ascii_whitespace()) {
            *at += 1;
        }
        if bytes.get(*at) == Some(&b'#') {
            while bytes.get(*at).is_some_and(|&b| b != b'\n') {
                *at += 1;
            }
            continue;
        }
        let start = *at;
        while bytes.get(*at).is_some_and(|b| !b.is_ascii_whitespace()) {
            *at += 1;
        }
        if start == *at {
            return Err(bad("PNM header ends early"));
        }
        return Ok(&bytes[start..*at]);
    }
}

fn number(bytes: &[u8], at: &mut usize) -> Result<usize, ImageError> {
    let t = token(bytes, at)?;
    std::str::from_utf8(t)
        .ok()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| bad("PNM header field is not a number"))
}

fn decode_pnm(bytes: &[u8]) -> Result<Frame, ImageError> {
    let mut at = 0;
    let grey = token(bytes, &mut at)? == b"P5";
    let width = number(bytes, &mut at)?;
    let height = number(bytes, &mut at)?;
    let maxval = number(bytes, &mut at)?;
    checked_size(width, height)?;
    if maxval == 0 || maxval > 65535 {
        return Err(bad(format!("PNM maxval {maxval} out of range")));
    }
    // Exactly one whitespace byte separates the header from the raster.
    at += 1;
    let sample_bytes = if maxval > 255 { 2 } else { 1 };
    let channels = if grey { 1 } else { 3 };
    let samples = width * height * channels;
    let raster = bytes
        .get(at..at + samples * sample_bytes)
        .ok_or_else(|| bad("PNM raster is shorter than its header says"))?;
    let scale = |v: usize| (v * 255 / maxval).min(255) as u8;
    let values: Vec<u8> = if sample_bytes == 2 {
        raster
            .chunks_exact(2)
            .map(|c| scale(usize::from(u16::from_be_bytes([c[0], c[1]]))))
            .collect()
    } else {
        raster.iter().map(|&v| scale(usize::from(v))).collect()
    };
    let rgb = if grey {
        values.iter().flat_map(|&v| [v, v, v]).collect()
    } else {
        values
    };
    Frame::new(width, height, rgb).ok_or_else(|| bad("PNM size mismatch"))
}

fn decode_png(bytes: &[u8]) -> Result<Frame, ImageError> {
    let mut decoder = png::Decoder::new(Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().map_err(|e| bad(format!("PNG: {e}")))?;
    let (width, height) = {
        let info = reader.info();
        (info.width as usize, info.height as usize)
    };
    checked_size(width, height)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| bad("PNG: output too large"))?;
    let mut buf = vec![0u8; size];
    let out = reader
        .next_frame(&mut buf)
        .map_err(|e| bad(format!("PNG: {e}")))?;
    let data = &buf[..out.buffer_size()];
    let rgb: Vec<u8> = match out.color_type {
        png::ColorType::Rgb => data.to_vec(),
        png::ColorType::Rgba => data
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect(),
        png::ColorType::Grayscale => data.iter().flat_map(|&v| [v, v, v]).collect(),
        png::ColorType::GrayscaleAlpha => data.chunks_exact(2).flat_map(|p| [p[0]; 3]).collect(),
        png::ColorType::Indexed => return Err(bad("PNG: palette not expanded")),
    };
    Frame::new(width, height, rgb).ok_or_else(|| bad("PNG size mismatch"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ppm_with_comments_and_pgm_decode() {
        let mut ppm = b"P6\n# a comment\n2 1\n255\n".to_vec();
        ppm.extend_from_slice(&[10, 20, 30, 40, 50, 60]);
        let f = decode(&ppm).expect("ppm");
        assert_eq!((f.width, f.height), (2, 1));
        assert_eq!(f.rgb, vec![10, 20, 30, 40, 50, 60]);
        let mut pgm = b"P5 1 1 65535\n".to_vec();
        pgm.extend_from_slice(&[0xFF, 0xFF]);
        assert_eq!(decode(&pgm).expect("pgm").rgb, vec![255, 255, 255]);
    }

    #[test]
    fn truncated_or_hostile_headers_are_errors() {
        assert!(decode(b"P6\n2 1\n255\n\x01\x02").is_err());
        assert!(decode(b"P6\n999999 1\n255\n").is_err());
        assert!(decode(b"P6\n2 x\n255\n").is_err());
        assert!(decode(b"P6").is_err());
        assert!(decode(b"GIF89a").is_err());
        assert!(decode(b"\x89PNG\r\n\x1a\nbroken").is_err());
    }

    #[test]
    fn png_rgb_round_trips() {
        let mut bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut bytes, 2, 2);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().expect("header");
            w.write_image_data(&[1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12])
                .expect("data");
        }
        let f = decode(&bytes).expect("png");
        assert_eq!((f.width, f.height), (2, 2));
        assert_eq!(f.rgb, (1..=12).collect::<Vec<u8>>());
    }
}
