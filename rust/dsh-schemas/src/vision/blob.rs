//! The colour blob: a perceptual schema that finds the pixels of one colour in a robot's
//! camera image and says where the thing of that colour is (a ball of a known radius).

use std::sync::{Arc, Mutex};

use dsh_base::lock_ignoring_poison;
use dsh_core::{CallbackResult, Context, FloatArray, Schema, Value};
use dsh_sim::Image;

use super::camera::{Camera, Optics};
use super::segment::{Blob, Classifier, ColourRange};
use crate::param_f64;

/// Where a blob puts a ball of radius `radius`, in the robot frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sighting {
    /// Bearing (rad) of the ball's centre from the robot's centre.
    pub bearing: f64,
    /// Distance (m) of the ball's centre from the robot's centre.
    pub distance: f64,
    /// The ball's centre [x, y] (m).
    pub position: [f64; 2],
    /// Apparent diameter (pixels).
    pub size: f64,
    /// Whether the blob is cut by the image's side or a part of the ball is hidden: its
    /// bearing is the centroid's of what is seen, no place to keep.
    pub cut: bool,
}

/// Locates the ball a `blob` of a `width` x `height` image shows. A sphere's outline spans the
/// azimuths of its centre plus and minus asin(radius / horizontal distance) exactly, whatever
/// its height in the image, so a whole blob's first and last columns give its bearing and its
/// distance (from its size). Its top row gives the distance too, as the tangent from the lens
/// over a ball resting on the floor (`top_elevation`); that one stands when the width cannot:
/// the image's side or bottom cuts the blob, or the two disagree by more than `AGREE` (a box
/// or a wall hides a side of the ball). Then the sighting is `cut` when its bearing is in
/// doubt too (the centroid of what is seen).
pub fn locate(blob: &Blob, width: usize, height: usize, optics: &Optics, radius: f64) -> Sighting {
    let f = optics.focal(width);
    let (cx, cy) = (width as f64 / 2.0, height as f64 / 2.0);
    let azimuth = |x: f64| ((cx - x) / f).atan();
    let (a0, a1) = (azimuth(blob.left as f64), azimuth(blob.right as f64));
    let by_size = radius / ((a0 - a1) / 2.0).max(1e-6).sin();
    let whole_az = (a0 + a1) / 2.0;
    let norm = (1.0 + whole_az.tan().powi(2)).sqrt();
    let top = ((cy - blob.top as f64) / f / norm).atan();
    let by_top = floor_distance(top, optics.height - radius, radius);
    let side_cut = blob.left == 0 || blob.right >= width;
    let hidden = (by_size - by_top).abs() > AGREE * by_top;
    let cut = side_cut || (hidden && blob.bottom < height);
    let (az, horizontal) = match (cut, blob.bottom >= height) {
        (true, _) => (azimuth(blob.centroid.0), by_top),
        (false, true) => (whole_az, by_top),
        (false, false) => (whole_az, by_size),
    };
    let heading = optics.mount.theta + optics.pan + az;
    let position = [
        optics.mount.x + horizontal * heading.cos(),
        optics.mount.y + horizontal * heading.sin(),
    ];
    Sighting {
        bearing: position[1].atan2(position[0]),
        distance: position[0].hypot(position[1]),
        position,
        size: (blob.right - blob.left).max(blob.bottom - blob.top) as f64,
        cut,
    }
}

/// How far (a share of the distance) the size's and the top row's estimates may differ in a
/// whole view of a ball: a few pixels at 3 m, beyond what rounding to pixels does.
const AGREE: f64 = 0.25;

/// The elevation (rad) of the top of a ball of `radius` resting on the floor `horizontal` m
/// from a lens `drop` m above the ball's centre: the centre's depression less the ball's
/// angular radius. It grows with the distance, towards the horizon.
pub fn top_elevation(horizontal: f64, drop: f64, radius: f64) -> f64 {
    let range = horizontal.hypot(drop);
    -(drop / horizontal).atan() + (radius / range).min(1.0).asin()
}

/// The horizontal distance at which a ball's top is seen at elevation `top`, by bisection
/// between just off the lens and 50 m.
fn floor_distance(top: f64, drop: f64, radius: f64) -> f64 {
    let (mut lo, mut hi) = (radius + 0.01, 50.0);
    for _ in 0..48 {
        let mid = (lo + hi) / 2.0;
        if top_elevation(mid, drop, radius) < top {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo + hi) / 2.0
}

/// The colour range a parent asks for: `color` ([r, g, b]) or `hue` (degrees; red when
/// neither), then `hue_tolerance` (15), `min_saturation` (0.5) and `min_value` (0.15).
pub fn colour_range(cx: &Context) -> ColourRange {
    let rgb = match cx.param("color") {
        Some(Value::List(c)) if c.len() == 3 => {
            let channel = |v: &Value| v.as_f64().unwrap_or(0.0).clamp(0.0, 255.0) as u8;
            Some([channel(&c[0]), channel(&c[1]), channel(&c[2])])
        }
        Some(Value::Array(a)) if a.data.len() == 3 => {
            Some([0, 1, 2].map(|i| a.data[i].clamp(0.0, 255.0) as u8))
        }
        _ => None,
    };
    let base = ColourRange::around(rgb.unwrap_or([255, 0, 0]));
    ColourRange {
        hue: param_f64(cx, "hue", base.hue),
        hue_tolerance: param_f64(cx, "hue_tolerance", base.hue_tolerance),
        min_saturation: param_f64(cx, "min_saturation", base.min_saturation),
        min_value: param_f64(cx, "min_value", base.min_value),
    }
}

/// Publishes `seen` (at least `min_pixels`, 12, of the colour), `pixels`, `pose` (the odometry
/// pose [x, y, theta] the frame was taken at) and, when seen, `bearing` and `distance` (rad, m:
/// the ball's centre from the robot's centre, the camera's pan included), `position` ([x, y],
/// robot frame), `cut` (the blob touches the image's side: see `Sighting`), `size` (apparent
/// diameter, pixels), `x` and `y` (the blob's centroid, pixels
/// from the image's top left) and `box` ([left, top, right, bottom], pixels). Its parent
/// modulates the colour (`colour_range`) and the ball's `radius` (0.1 m), which the distance
/// is estimated from. It asks its camera for a frame each iteration, and only then.
pub struct ColourBlob {
    camera: Arc<dyn Camera>,
    image: Mutex<Image>,
    classifier: Mutex<Option<Classifier>>,
}

impl ColourBlob {
    pub fn new(camera: Arc<dyn Camera>) -> ColourBlob {
        ColourBlob {
            camera,
            image: Mutex::default(),
            classifier: Mutex::default(),
        }
    }
}

impl Schema for ColourBlob {
    fn on_activate(&self, cx: &Context) -> CallbackResult<()> {
        self.camera.attend(&cx.name())
    }

    fn on_deactivate(&self, cx: &Context) -> CallbackResult<()> {
        self.camera.ignore(&cx.name())
    }

    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        let range = colour_range(cx);
        let mut classifier = lock_ignoring_poison(&self.classifier);
        if classifier.as_ref().is_none_or(|c| *c.range() != range) {
            *classifier = Some(Classifier::new(range));
        }
        let mut image = lock_ignoring_poison(&self.image);
        let Some(pose) = self.camera.grab(&mut image)? else {
            return Ok(()); // no frame yet
        };
        let blob = classifier
            .as_ref()
            .and_then(|c| c.blob(&image.data, image.width, image.height));
        let min_pixels = param_f64(cx, "min_pixels", 12.0).max(1.0) as usize;
        let pixels = blob.map_or(0, |b| b.pixels);
        let mut stimuli = vec![
            ("seen".into(), Value::Bool(pixels >= min_pixels)),
            ("pixels".into(), Value::Int(pixels as i64)),
            (
                "pose".into(),
                Value::List(pose.map(Value::Float).to_vec().into()),
            ),
        ];
        if let Some(b) = blob.filter(|_| pixels >= min_pixels) {
            let radius = param_f64(cx, "radius", 0.1);
            let optics = self.camera.optics();
            let s = locate(&b, image.width, image.height, &optics, radius);
            let corners = [b.left, b.top, b.right, b.bottom].map(|v| v as f64);
            stimuli.extend([
                ("bearing".into(), Value::Float(s.bearing)),
                ("distance".into(), Value::Float(s.distance)),
                ("position".into(), floats(&s.position)),
                ("cut".into(), Value::Bool(s.cut)),
                ("size".into(), Value::Float(s.size)),
                ("x".into(), Value::Float(b.centroid.0)),
                ("y".into(), Value::Float(b.centroid.1)),
                ("box".into(), floats(&corners)),
            ]);
        }
        cx.publish(stimuli);
        Ok(())
    }
}

/// A short list of numbers as a stimulus (a numpy array in Python).
pub(crate) fn floats(values: &[f64]) -> Value {
    Value::Array(FloatArray::vector(values.to_vec()).into())
}
