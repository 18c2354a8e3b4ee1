//! Colour segmentation: which pixels of an RGB image have a colour (a hue within a tolerance,
//! saturated and bright enough), and the blob they make: count, centroid, bounding box.
//!
//! The test is a table of 32768 entries, one per colour at 5 bits a channel (built from each
//! cell's centre when the thresholds change, a few hundred microseconds), so classifying a
//! pixel is one load from a table that stays in the L1 cache: no division, no branch on the
//! colour. The quantization moves a threshold by at most 4 of 256 levels a channel.

/// The colours a blob is made of: hue (degrees, 0 red, 120 green, 240 blue) within
/// `hue_tolerance` either side, saturation and value (0 to 1) at least the minimums.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColourRange {
    pub hue: f64,
    pub hue_tolerance: f64,
    pub min_saturation: f64,
    pub min_value: f64,
}

impl ColourRange {
    /// The range around the hue of `rgb`, with the defaults a shaded ball needs: 15 degrees of
    /// hue, saturation 0.5, value 0.15 (the far side of a ball in shadow).
    pub fn around(rgb: [u8; 3]) -> ColourRange {
        ColourRange {
            hue: hsv(rgb).0,
            hue_tolerance: 15.0,
            min_saturation: 0.5,
            min_value: 0.15,
        }
    }

    /// Whether a colour of hue, saturation and value `(h, s, v)` is in the range.
    pub fn contains(&self, (h, s, v): (f64, f64, f64)) -> bool {
        let off = (h - self.hue).rem_euclid(360.0);
        s >= self.min_saturation
            && v >= self.min_value
            && off.min(360.0 - off) <= self.hue_tolerance
    }
}

/// Hue (degrees in [0, 360)), saturation and value (0 to 1) of an RGB colour, as OpenCV's
/// `COLOR_RGB2HSV` defines them (at full precision).
pub fn hsv([r, g, b]: [u8; 3]) -> (f64, f64, f64) {
    let (r, g, b) = (f64::from(r), f64::from(g), f64::from(b));
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let delta = max - min;
    let v = max / 255.0;
    if max == 0.0 || delta == 0.0 {
        return (0.0, 0.0, v);
    }
    let h = if max == r {
        60.0 * (g - b) / delta
    } else if max == g {
        120.0 + 60.0 * (b - r) / delta
    } else {
        240.0 + 60.0 * (r - g) / delta
    };
    (h.rem_euclid(360.0), delta / max, v)
}

const BITS: u32 = 5;
const CELLS: usize = 1 << (3 * BITS);

/// The table's index of a colour.
#[inline(always)]
fn cell(r: u8, g: u8, b: u8) -> usize {
    let q = |c: u8| usize::from(c >> (8 - BITS));
    (q(r) << (2 * BITS)) | (q(g) << BITS) | q(b)
}

/// A colour range ready to classify pixels.
#[derive(Clone)]
pub struct Classifier {
    range: ColourRange,
    table: Box<[u8]>,
}

impl std::fmt::Debug for Classifier {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Classifier")
            .field("range", &self.range)
            .finish()
    }
}

/// The pixels of one colour in an image: how many, their centroid (pixels, column and row,
/// from the top left corner), and the box round them (`left..right`, `top..bottom`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Blob {
    pub pixels: usize,
    pub centroid: (f64, f64),
    pub left: usize,
    pub right: usize,
    pub top: usize,
    pub bottom: usize,
}

impl Classifier {
    pub fn new(range: ColourRange) -> Classifier {
        let half = 1u8 << (7 - BITS);
        let mut table = vec![0u8; CELLS].into_boxed_slice();
        for (i, slot) in table.iter_mut().enumerate() {
            let level =
                |shift: u32| (((i >> shift) & ((1 << BITS) - 1)) as u8) << (8 - BITS) | half;
            let rgb = [level(2 * BITS), level(BITS), level(0)];
            *slot = u8::from(range.contains(hsv(rgb)));
        }
        Classifier { range, table }
    }

    pub fn range(&self) -> &ColourRange {
        &self.range
    }

    /// Whether the classifier takes `rgb` for its colour (by its table's cell).
    pub fn matches(&self, [r, g, b]: [u8; 3]) -> bool {
        self.table[cell(r, g, b)] != 0
    }

    /// The blob of the classifier's colour in the `width` x `height` RGB image `rgb` (row-major,
    /// 3 bytes a pixel), None when no pixel has it or the buffer is shorter than the size says.
    pub fn blob(&self, rgb: &[u8], width: usize, height: usize) -> Option<Blob> {
        let row_bytes = width.checked_mul(3)?;
        let image = rgb.get(..row_bytes.checked_mul(height)?)?;
        let table = &self.table[..CELLS];
        let (mut pixels, mut sum_c, mut sum_r) = (0usize, 0usize, 0usize);
        let (mut left, mut right, mut top, mut bottom) = (usize::MAX, 0, usize::MAX, 0);
        for (row, line) in image.chunks_exact(row_bytes.max(1)).enumerate() {
            let (mut count, mut sum, mut first, mut last) = (0usize, 0usize, usize::MAX, 0);
            for (c, px) in line.chunks_exact(3).enumerate() {
                let m = usize::from(table[cell(px[0], px[1], px[2])]);
                count += m;
                sum += m * c;
                if m != 0 {
                    first = first.min(c);
                    last = c;
                }
            }
            if count > 0 {
                pixels += count;
                sum_c += sum;
                sum_r += count * row;
                left = left.min(first);
                right = right.max(last + 1);
                top = top.min(row);
                bottom = row + 1;
            }
        }
        (pixels > 0).then(|| Blob {
            pixels,
            centroid: (
                sum_c as f64 / pixels as f64 + 0.5,
                sum_r as f64 / pixels as f64 + 0.5,
            ),
            left,
            right,
            top,
            bottom,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hsv_is_opencvs() {
        assert_eq!(hsv([255, 0, 0]), (0.0, 1.0, 1.0));
        assert_eq!(hsv([0, 255, 0]).0, 120.0);
        assert_eq!(hsv([0, 0, 255]).0, 240.0);
        let (h, s, v) = hsv([230, 40, 30]);
        assert!(
            (h - 3.0).abs() < 1e-9 && (s - 200.0 / 230.0).abs() < 1e-12,
            "{h} {s}"
        );
        assert!((v - 230.0 / 255.0).abs() < 1e-12);
        assert_eq!(hsv([255, 0, 10]).0, 360.0 - 60.0 * 10.0 / 255.0);
        assert_eq!(hsv([7, 7, 7]), (0.0, 0.0, 7.0 / 255.0));
    }

    #[test]
    fn the_table_agrees_with_the_exact_test_away_from_its_thresholds() {
        let range = ColourRange::around([230, 40, 30]);
        let classifier = Classifier::new(range);
        let mut rng = dsh_sim::rng::Rng::new(3);
        let (mut checked, mut wrong) = (0, 0);
        for _ in 0..20_000 {
            let rgb = [0, 0, 0].map(|_: u8| (rng.next_f64() * 256.0) as u8);
            // Colours whose cell straddles a threshold may go either way.
            let cell_colours = [0u8, 7].map(|d| rgb.map(|c| (c & 0xF8) | d));
            let exact = cell_colours.map(|c| range.contains(hsv(c)));
            if exact[0] != exact[1] {
                continue;
            }
            checked += 1;
            wrong += usize::from(classifier.matches(rgb) != range.contains(hsv(rgb)));
        }
        assert!(checked > 15_000);
        assert!(wrong * 100 < checked, "{wrong} of {checked}");
    }

    #[test]
    fn a_blob_is_its_pixels_count_centroid_and_box() {
        let (w, h) = (8, 6);
        let mut image = vec![90u8; w * h * 3];
        for (row, col) in [(1, 2), (1, 3), (2, 2), (2, 3), (4, 6)] {
            image[(row * w + col) * 3..][..3].copy_from_slice(&[20, 40, 220]);
        }
        let blue = Classifier::new(ColourRange::around([30, 60, 220]));
        let blob = blue.blob(&image, w, h).unwrap();
        assert_eq!(blob.pixels, 5);
        assert_eq!((blob.left, blob.right, blob.top, blob.bottom), (2, 7, 1, 5));
        assert!((blob.centroid.0 - (16.0 / 5.0 + 0.5)).abs() < 1e-12);
        assert!((blob.centroid.1 - (10.0 / 5.0 + 0.5)).abs() < 1e-12);
        assert_eq!(
            Classifier::new(ColourRange::around([230, 40, 30])).blob(&image, w, h),
            None
        );
        assert_eq!(
            blue.blob(&image[..10], w, h),
            None,
            "a short buffer is no image"
        );
    }
}
