//! A frame in the bytes of each oculo image kind: 320×240 B,G,R (1018), 320×240 grey (1016,
//! (B+G+R)/3 as JDE computes it), native-size B,G,R (1020). Other sizes are scaled to 320×240
//! by nearest neighbour. The header line and the pixels are kept apart ([`Encoded`]) because
//! they go out in separate writes (see `send.rs`).
use std::sync::Arc;

use dsh_proto::jde::{ImageHeader, ImageKind, Message};

use crate::source::Frame;

/// The SIF-NTSC size of codes 1015-1018.
pub const SIF: (usize, usize) = (320, 240);

/// The pixel of `frame` that lands on (row, col) of a `w × h` image.
fn sample(frame: &Frame, w: usize, h: usize, row: usize, col: usize) -> &[u8] {
    let r = row * frame.height / h;
    let c = col * frame.width / w;
    let i = (r * frame.width + c) * 3;
    &frame.rgb[i..i + 3]
}

/// A frame in one image kind, ready to send to any number of clients: the header line and the
/// raw bytes, shared.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Encoded {
    pub header: Arc<[u8]>,
    pub pixels: Arc<[u8]>,
}

/// `frame` as `kind` for `device`, tagged `tag`.
pub fn encode_parts(frame: &Frame, kind: ImageKind, device: u32, tag: u64) -> Encoded {
    let (w, h) = match kind {
        ImageKind::Rgb => (frame.width, frame.height),
        ImageKind::Grey | ImageKind::RgbSif => SIF,
    };
    let bpp = if kind == ImageKind::Grey { 1 } else { 3 };
    let header = Message::ImageHeader(ImageHeader {
        kind,
        tag,
        device,
        columns: w as u32,
        rows: h as u32,
        bytes_per_pixel: bpp,
    })
    .to_line();
    let mut out = Vec::with_capacity(w * h * bpp as usize);
    let pixels: Box<dyn Iterator<Item = &[u8]>> = if (w, h) == (frame.width, frame.height) {
        Box::new(frame.rgb.chunks_exact(3))
    } else {
        Box::new((0..h).flat_map(move |row| (0..w).map(move |col| sample(frame, w, h, row, col))))
    };
    if bpp == 1 {
        out.extend(
            pixels.map(|p| ((u16::from(p[0]) + u16::from(p[1]) + u16::from(p[2])) / 3) as u8),
        );
    } else {
        for p in pixels {
            out.extend_from_slice(&[p[2], p[1], p[0]]);
        }
    }
    Encoded {
        header: header.into_bytes().into(),
        pixels: out.into(),
    }
}

/// The header line and raw bytes of `frame` as `kind`, back to back (what a client reads).
pub fn encode(frame: &Frame, kind: ImageKind, device: u32, tag: u64) -> Vec<u8> {
    let parts = encode_parts(frame, kind, device, tag);
    [&parts.header[..], &parts.pixels[..]].concat()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body(bytes: &[u8]) -> (&str, &[u8]) {
        let nl = bytes.iter().position(|&b| b == b'\n').expect("header");
        (
            std::str::from_utf8(&bytes[..nl]).expect("text"),
            &bytes[nl + 1..],
        )
    }

    #[test]
    fn colour_is_bgr_and_grey_is_the_channel_mean() {
        let f = Frame::new(2, 1, vec![10, 20, 30, 200, 100, 0]).expect("frame");
        let bytes = encode(&f, ImageKind::Rgb, 0, 7);
        let (header, data) = body(&bytes);
        assert_eq!(header, "1020 7 0 2 1 3");
        assert_eq!(data, &[30, 20, 10, 0, 100, 200]);
        let bytes = encode(&f, ImageKind::Grey, 1, 8);
        let (header, data) = body(&bytes);
        assert_eq!(header, "1016 8 1 320 240 1");
        assert_eq!(data.len(), 320 * 240);
        // Left half from pixel 0, right half from pixel 1.
        assert_eq!((data[0], data[319]), (20, 100));
    }

    #[test]
    fn sif_colour_has_230400_bytes() {
        let f = Frame::new(640, 480, vec![7; 640 * 480 * 3]).expect("frame");
        let bytes = encode(&f, ImageKind::RgbSif, 0, 1);
        let (header, data) = body(&bytes);
        assert_eq!(header, "1018 1 0 320 240 3");
        assert_eq!(data.len(), 230_400);
    }
}
