//! Vision (the paper's section 3.3, its webcam): perceptual schemas over a robot's camera.
//! [`ColourBlob`] segments one colour (the parent says which, and how tolerant) and locates
//! the ball it shows; [`BallTracker`], built on it, keeps the ball's place while it is out of
//! view. They read any [`Camera`] ([`SimCamera`]: the simulator's, rendered only when asked;
//! [`OculoCamera`]: a robot's behind the camera server, a frame asked for each time), so an
//! image is taken only while a schema that needs it is awake.

pub mod blob;
pub mod camera;
pub mod oculo;
pub mod segment;
pub mod tracker;

pub use blob::{ColourBlob, Sighting, locate};
pub use camera::{Camera, Optics, SimCamera};
pub use oculo::OculoCamera;
pub use segment::{Blob, Classifier, ColourRange, hsv};
pub use tracker::BallTracker;
