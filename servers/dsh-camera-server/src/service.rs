//! What oculo clients' messages mean: an image query is answered with one frame (a client gets
//! a frame only when it asks), at the camera's pace through [`Camera`], or at once when unpaced;
//! pan-tilt commands, limits and encoder subscriptions where the source has a pan-tilt unit;
//! goodbye ends the session.
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use dsh_base::lock_ignoring_poison;
use dsh_net::server::{ClientId, Flow, Outbox, Service};
use dsh_proto::jde::{ImageKind, Message, Stream};

use crate::camera::Camera;
use crate::convert::encode_parts;
use crate::pantilt::{self, PanTilt};
use crate::send::{Sent, send_frame};
use crate::source::{Frame, FrameSource};
use crate::stats::{FrameCounters, bump};

/// The oculo service shared by every client session.
pub struct Oculo {
    source: Mutex<Box<dyn FrameSource>>,
    pantilt: Option<Mutex<PanTilt>>,
    /// The paced camera; `None` answers every request at once with a new frame.
    camera: Option<Camera>,
    counters: Arc<FrameCounters>,
    /// Clients subscribed to the pan-tilt encoders.
    subscribers: Mutex<HashMap<ClientId, Outbox>>,
    /// Tags of unpaced frames (the camera numbers its own).
    frame_tags: AtomicU64,
    pantilt_tags: AtomicU64,
}

pub struct Client {
    id: ClientId,
    outbox: Outbox,
    /// Raised when the client's stream went out of step: the session ends.
    out_of_step: Arc<AtomicBool>,
}

impl Oculo {
    /// The service over `source`, taking a frame every `period` (`None`: one per request).
    pub fn new(source: Box<dyn FrameSource>, period: Option<Duration>) -> Arc<Oculo> {
        let pantilt = source
            .has_pantilt()
            .then(|| Mutex::new(PanTilt::new(Instant::now())));
        let counters = Arc::new(FrameCounters::default());
        Arc::new(Oculo {
            source: Mutex::new(source),
            pantilt,
            camera: period.map(|p| Camera::new(p, Arc::clone(&counters))),
            counters,
            subscribers: Mutex::new(HashMap::new()),
            frame_tags: AtomicU64::new(0),
            pantilt_tags: AtomicU64::new(0),
        })
    }

    pub fn counters(&self) -> &FrameCounters {
        &self.counters
    }

    pub fn is_paced(&self) -> bool {
        self.camera.is_some()
    }

    /// The camera thread's body (returns at once when unpaced): runs until [`Oculo::stop_camera`].
    pub fn run_camera(&self) {
        if let Some(camera) = &self.camera {
            camera.run(|device| self.capture(device));
        }
    }

    pub fn stop_camera(&self) {
        if let Some(camera) = &self.camera {
            camera.stop();
        }
    }

    /// A frame of `device` at the current pan.
    fn capture(&self, device: u32) -> Option<Arc<Frame>> {
        let pan = self.pan();
        lock_ignoring_poison(&self.source).capture(device, pan)
    }

    /// The old way, kept as `rate 0`: a freshly taken frame for every request, at once.
    fn answer_now(&self, client: &Client, kind: ImageKind, device: u32) -> Flow {
        let Some(frame) = self.capture(device) else {
            return Flow::Unsupported;
        };
        bump(&self.counters.frames_rendered);
        let tag = self.frame_tags.fetch_add(1, Ordering::Relaxed) + 1;
        match send_frame(&client.outbox, &encode_parts(&frame, kind, device, tag)) {
            Sent::Whole => bump(&self.counters.frames_sent),
            Sent::Dropped => {}
            Sent::OutOfStep => {
                bump(&self.counters.out_of_step);
                return Flow::Goodbye;
            }
        }
        Flow::Continue
    }

    pub fn has_pantilt(&self) -> bool {
        self.pantilt.is_some()
    }

    /// Pushes one pan-tilt encoder reading to every subscriber (the unit is polled every
    /// 100 ms, so each poll is a new reading).
    pub fn publish_pantilt(&self) {
        let Some(pt) = &self.pantilt else { return };
        let subscribers = lock_ignoring_poison(&self.subscribers);
        if subscribers.is_empty() {
            return;
        }
        let (pan_deg, tilt_deg) = lock_ignoring_poison(pt).position(Instant::now());
        let tag = self.pantilt_tags.fetch_add(1, Ordering::Relaxed) + 1;
        let line: Arc<[u8]> = Message::PantiltEncoders {
            tag,
            pan_deg,
            tilt_deg,
        }
        .to_line()
        .into_bytes()
        .into();
        for outbox in subscribers.values() {
            outbox.send(Arc::clone(&line));
        }
    }

    fn pan(&self) -> f64 {
        self.pantilt.as_ref().map_or(0.0, |pt| {
            lock_ignoring_poison(pt).position(Instant::now()).0
        })
    }
}

impl Service for Oculo {
    type Client = Client;

    fn connected(&self, id: ClientId, _name: &str, outbox: Outbox) -> Client {
        let out_of_step = Arc::new(AtomicBool::new(false));
        if let Some(camera) = &self.camera {
            camera.join(id, outbox.clone(), Arc::clone(&out_of_step));
        }
        Client {
            id,
            outbox,
            out_of_step,
        }
    }

    fn message(&self, client: &mut Client, message: Message) -> Flow {
        if client.out_of_step.load(Ordering::Relaxed) {
            // It would read anything sent now as the pixels it missed: better gone.
            dsh_base::log::info!("oculo", "client {} out of step", client.id);
            return Flow::Goodbye;
        }
        match message {
            Message::ImageQuery { kind, device } => match &self.camera {
                Some(camera) => {
                    camera.request(client.id, device, kind);
                    Flow::Continue
                }
                None => self.answer_now(client, kind, device),
            },
            Message::OculoGoodbye => Flow::Goodbye,
            _ => match &self.pantilt {
                Some(pt) => self.pantilt_message(pt, client, message),
                None => Flow::Unsupported,
            },
        }
    }

    fn disconnected(&self, client: Client) {
        lock_ignoring_poison(&self.subscribers).remove(&client.id);
        if let Some(camera) = &self.camera {
            camera.leave(client.id);
        }
    }
}

impl Oculo {
    fn pantilt_message(&self, pt: &Mutex<PanTilt>, client: &Client, message: Message) -> Flow {
        match message {
            Message::PantiltPosition {
                pan_deg,
                tilt_deg,
                speeds,
            } => lock_ignoring_poison(pt).command(pan_deg, tilt_deg, speeds, Instant::now()),
            Message::PantiltLimitsQuery => {
                let limits = Message::PantiltLimits {
                    max_pan: pantilt::MAX_PAN,
                    max_tilt: pantilt::MAX_TILT,
                    min_pan: pantilt::MIN_PAN,
                    min_tilt: pantilt::MIN_TILT,
                    max_pan_speed: pantilt::MAX_SPEED,
                    max_tilt_speed: pantilt::MAX_SPEED,
                };
                client.outbox.send(limits.to_line().into_bytes().into());
            }
            Message::Subscribe(Stream::PantiltEncoders) => {
                lock_ignoring_poison(&self.subscribers).insert(client.id, client.outbox.clone());
            }
            Message::Unsubscribe(Stream::PantiltEncoders) => {
                lock_ignoring_poison(&self.subscribers).remove(&client.id);
            }
            _ => return Flow::Unsupported,
        }
        Flow::Continue
    }
}
