//! Where frames come from: a [`FrameSource`] gives an RGB frame of a device on request, at the
//! camera's current pan when it has one. The simulator's camera is a [`Callback`] (so
//! `dsh serve` can render it from the in-process world); [`Pattern`] is a synthetic test image;
//! image files are in [`crate::file`].
use std::sync::Arc;

/// An RGB image, row-major from the top-left, 3 bytes per pixel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    pub width: usize,
    pub height: usize,
    /// `width * height * 3` bytes, R, G, B.
    pub rgb: Vec<u8>,
}

impl Frame {
    /// A frame from RGB bytes, or `None` when the size does not match.
    pub fn new(width: usize, height: usize, rgb: Vec<u8>) -> Option<Frame> {
        (width > 0 && height > 0 && width.checked_mul(height)?.checked_mul(3)? == rgb.len())
            .then_some(Frame { width, height, rgb })
    }
}

/// A camera, or something that serves as one.
pub trait FrameSource: Send {
    /// The frame of `device` now, with the camera panned `pan_deg` (counter-clockwise) when
    /// [`FrameSource::has_pantilt`]; `None` when the device does not exist or fails.
    fn capture(&mut self, device: u32, pan_deg: f64) -> Option<Arc<Frame>>;

    /// Whether the source has a pan-tilt unit (the simulator's camera can pan).
    fn has_pantilt(&self) -> bool {
        false
    }
}

/// A source that calls a function for each frame: `(device, pan_deg) -> frame`.
pub struct Callback<F> {
    render: F,
    pantilt: bool,
}

impl<F: FnMut(u32, f64) -> Option<Frame> + Send> Callback<F> {
    /// `pantilt` says whether the rendered camera follows the pan.
    pub fn new(render: F, pantilt: bool) -> Self {
        Self { render, pantilt }
    }
}

impl<F: FnMut(u32, f64) -> Option<Frame> + Send> FrameSource for Callback<F> {
    fn capture(&mut self, device: u32, pan_deg: f64) -> Option<Arc<Frame>> {
        (self.render)(device, pan_deg).map(Arc::new)
    }

    fn has_pantilt(&self) -> bool {
        self.pantilt
    }
}

/// One still frame served for device 0 on every request (an image file, or the test pattern).
pub struct Still(Arc<Frame>);

impl Still {
    pub fn new(frame: Frame) -> Self {
        Self(Arc::new(frame))
    }
}

impl FrameSource for Still {
    fn capture(&mut self, device: u32, _pan_deg: f64) -> Option<Arc<Frame>> {
        (device == 0).then(|| Arc::clone(&self.0))
    }
}

/// The test pattern: eight vertical colour bars over a grey ramp, 320×240. Its colours are
/// distinct in every channel, so a swapped R and B shows at once.
pub struct Pattern;

impl Pattern {
    pub const BARS: [[u8; 3]; 8] = [
        [255, 255, 255],
        [255, 255, 0],
        [0, 255, 255],
        [0, 255, 0],
        [255, 0, 255],
        [255, 0, 0],
        [0, 0, 255],
        [0, 0, 0],
    ];

    /// The pattern as a frame of `width × height` (bars in the top three quarters).
    pub fn frame(width: usize, height: usize) -> Frame {
        let mut rgb = Vec::with_capacity(width * height * 3);
        for row in 0..height {
            for col in 0..width {
                let px = if row < height * 3 / 4 {
                    Self::BARS[col * 8 / width.max(1)]
                } else {
                    let v = (col * 255 / width.saturating_sub(1).max(1)) as u8;
                    [v, v, v]
                };
                rgb.extend_from_slice(&px);
            }
        }
        Frame { width, height, rgb }
    }

    pub fn source() -> Still {
        Still::new(Self::frame(320, 240))
    }
}
