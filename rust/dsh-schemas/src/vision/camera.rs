//! Where the colour schemas get images, whatever the robot: a camera's optics (where it sits,
//! where it looks, its field of view) and its frames with the odometry pose each was taken at,
//! asked for only while a schema that needs them is awake (attention).

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use dsh_core::{CallbackError, CallbackResult};
use dsh_sim::{CameraConfig, Image, Pose, RobotId};

use dsh_sim::SimWorld;

/// A camera's geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Optics {
    /// Where the lens sits in the robot frame, looking along its heading (before the pan).
    pub mount: Pose,
    /// Height of the lens above the floor (m).
    pub height: f64,
    /// Horizontal field of view (rad).
    pub hfov: f64,
    /// Pan (rad, counter-clockwise) of the camera on its mount.
    pub pan: f64,
}

impl Optics {
    /// The focal length (pixels) of an image `width` pixels wide.
    pub fn focal(&self, width: usize) -> f64 {
        (width as f64 / 2.0) / (self.hfov / 2.0).tan()
    }
}

/// A robot's camera as the colour schemas read it.
pub trait Camera: Send + Sync + 'static {
    /// The camera's geometry now.
    fn optics(&self) -> Optics;
    /// The next frame into `image` (its buffer reused), with the odometry pose [x, y, theta]
    /// the robot had when it was taken; None while there is none (a link down).
    fn grab(&self, image: &mut Image) -> CallbackResult<Option<[f64; 3]>>;
    /// `who` woke and needs images from now on.
    fn attend(&self, _who: &str) -> CallbackResult<()> {
        Ok(())
    }
    /// `who` went to sleep.
    fn ignore(&self, _who: &str) -> CallbackResult<()> {
        Ok(())
    }
    /// Frames taken (rendered, or received) for the schemas so far.
    fn frames(&self) -> u64;
}

/// Robot `robot`'s camera in a simulated world: each grab renders the view then, so nothing is
/// rendered while no schema asks.
pub struct SimCamera {
    sim: Arc<dyn SimWorld>,
    robot: RobotId,
    config: CameraConfig,
    optics: Optics,
    frames: AtomicU64,
}

impl SimCamera {
    pub fn new(
        sim: Arc<dyn SimWorld>,
        robot: RobotId,
        config: CameraConfig,
    ) -> Result<SimCamera, String> {
        let (mount, height) = crate::read_robot(&*sim, robot, |r| {
            (r.model().camera_pose, r.model().camera_height)
        })
        .map_err(|e| e.message)?;
        Ok(SimCamera {
            sim,
            robot,
            optics: Optics {
                mount,
                height,
                hfov: config.hfov,
                pan: config.pan,
            },
            config,
            frames: AtomicU64::new(0),
        })
    }
}

impl Camera for SimCamera {
    fn optics(&self) -> Optics {
        self.optics
    }

    fn grab(&self, image: &mut Image) -> CallbackResult<Option<[f64; 3]>> {
        let mut out = Err(format!("no robot {} in the world", self.robot.0));
        self.sim.with_world(&mut |w| {
            out = w
                .render_camera(self.robot, &self.config, image)
                .map_err(|e| e.to_string())
                .and_then(|()| {
                    let o = w.robot(self.robot).map_err(|e| e.to_string())?.odometry();
                    Ok(Some([o.x, o.y, o.theta]))
                });
        });
        self.frames.fetch_add(1, Ordering::Relaxed);
        out.map_err(CallbackError::new)
    }

    fn frames(&self) -> u64 {
        self.frames.load(Ordering::Relaxed)
    }
}
