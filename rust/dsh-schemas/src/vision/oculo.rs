//! The camera of a robot behind the paper's servers: frames from oculo, asked for one per
//! grab (so a schema asleep asks for none, and the camera server renders none for it), with
//! the robot's odometry from its otos client at the moment the frame is in.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use dsh_core::CallbackResult;
use dsh_net::client::{OculoClient, OtosClient};
use dsh_proto::jde::ImageKind;
use dsh_sim::{Image, Pose};

use super::camera::{Camera, Optics};

/// How long a grab waits for its frame: a few periods of the camera's 30 Hz.
const WAIT: Duration = Duration::from_millis(500);

/// A robot's camera behind oculo, its odometry in the frame of `origin` (as `OtosSource`'s).
pub struct OculoCamera {
    oculo: Arc<OculoClient>,
    otos: Arc<OtosClient>,
    origin: Pose,
    optics: Optics,
    frames: AtomicU64,
}

impl OculoCamera {
    pub fn new(
        oculo: Arc<OculoClient>,
        otos: Arc<OtosClient>,
        origin: Pose,
        optics: Optics,
    ) -> OculoCamera {
        OculoCamera {
            oculo,
            otos,
            origin,
            optics,
            frames: AtomicU64::new(0),
        }
    }
}

impl Camera for OculoCamera {
    /// The pan is the pan-tilt unit's latest encoder reading (counter-clockwise), once the
    /// client has subscribed to them; 0 before.
    fn optics(&self) -> Optics {
        let pan = self.oculo.pantilt().map_or(0.0, |p| p.pan_deg.to_radians());
        Optics { pan, ..self.optics }
    }

    /// One `1017` request and its frame, B, G, R turned to R, G, B. A link that is down or a
    /// frame that does not come is no frame this time, not a fault: the link reconnects, and
    /// the blob's `seen` ages meanwhile (docs/servers.md, "Link faults").
    fn grab(&self, image: &mut Image) -> CallbackResult<Option<[f64; 3]>> {
        let Ok(frame) = self.oculo.image(ImageKind::RgbSif, 0, WAIT) else {
            return Ok(None);
        };
        let (w, h) = (frame.header.columns as usize, frame.header.rows as usize);
        if frame.header.bytes_per_pixel != 3 || frame.data.len() != w * h * 3 {
            return Ok(None); // the client checked the sizes; a server of another kind
        }
        self.frames.fetch_add(1, Ordering::Relaxed);
        image.width = w;
        image.height = h;
        image.data.clear();
        image
            .data
            .extend(frame.data.chunks_exact(3).flat_map(|p| [p[2], p[1], p[0]]));
        let encoders = self
            .otos
            .with_state(|s| s.encoders.as_ref().map(|e| e.value));
        Ok(encoders.map(|e| {
            let p = crate::source::otos_pose(&self.origin, e);
            [p.x, p.y, p.theta]
        }))
    }

    fn frames(&self) -> u64 {
        self.frames.load(Ordering::Relaxed)
    }
}
