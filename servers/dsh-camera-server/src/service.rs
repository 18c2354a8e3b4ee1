//! What oculo clients' messages mean: an image query captures one frame and queues its header
//! and bytes (a client gets a frame only when it asks); pan-tilt commands, limits and encoder
//! subscriptions where the source has a pan-tilt unit; goodbye ends the session.
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

use dsh_net::server::{ClientId, Flow, Outbox, Service};
use dsh_proto::jde::{Message, Stream};

use crate::convert::encode;
use crate::pantilt::{self, PanTilt};
use crate::source::FrameSource;

fn lock<T: ?Sized>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The oculo service shared by every client session.
pub struct Oculo {
    source: Mutex<Box<dyn FrameSource>>,
    pantilt: Option<Mutex<PanTilt>>,
    /// Clients subscribed to the pan-tilt encoders.
    subscribers: Mutex<HashMap<ClientId, Outbox>>,
    frame_tags: AtomicU64,
    pantilt_tags: AtomicU64,
}

pub struct Client {
    id: ClientId,
    outbox: Outbox,
}

impl Oculo {
    pub fn new(source: Box<dyn FrameSource>) -> Arc<Oculo> {
        let pantilt = source
            .has_pantilt()
            .then(|| Mutex::new(PanTilt::new(Instant::now())));
        Arc::new(Oculo {
            source: Mutex::new(source),
            pantilt,
            subscribers: Mutex::new(HashMap::new()),
            frame_tags: AtomicU64::new(0),
            pantilt_tags: AtomicU64::new(0),
        })
    }

    pub fn has_pantilt(&self) -> bool {
        self.pantilt.is_some()
    }

    /// Pushes one pan-tilt encoder reading to every subscriber (the unit is polled every
    /// 100 ms, so each poll is a new reading).
    pub fn publish_pantilt(&self) {
        let Some(pt) = &self.pantilt else { return };
        let subscribers = lock(&self.subscribers);
        if subscribers.is_empty() {
            return;
        }
        let (pan_deg, tilt_deg) = lock(pt).position(Instant::now());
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
        self.pantilt
            .as_ref()
            .map_or(0.0, |pt| lock(pt).position(Instant::now()).0)
    }
}

impl Service for Oculo {
    type Client = Client;

    fn connected(&self, id: ClientId, _name: &str, outbox: Outbox) -> Client {
        Client { id, outbox }
    }

    fn message(&self, client: &mut Client, message: Message) -> Flow {
        match message {
            Message::ImageQuery { kind, device } => {
                let pan = self.pan();
                let Some(frame) = lock(&self.source).capture(device, pan) else {
                    return Flow::Unsupported;
                };
                let tag = self.frame_tags.fetch_add(1, Ordering::Relaxed) + 1;
                client.outbox.send(encode(&frame, kind, device, tag).into());
                Flow::Continue
            }
            Message::OculoGoodbye => Flow::Goodbye,
            _ => match &self.pantilt {
                Some(pt) => self.pantilt_message(pt, client, message),
                None => Flow::Unsupported,
            },
        }
    }

    fn disconnected(&self, client: Client) {
        lock(&self.subscribers).remove(&client.id);
    }
}

impl Oculo {
    fn pantilt_message(&self, pt: &Mutex<PanTilt>, client: &Client, message: Message) -> Flow {
        match message {
            Message::PantiltPosition {
                pan_deg,
                tilt_deg,
                speeds,
            } => lock(pt).command(pan_deg, tilt_deg, speeds, Instant::now()),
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
                lock(&self.subscribers).insert(client.id, client.outbox.clone());
            }
            Message::Unsubscribe(Stream::PantiltEncoders) => {
                lock(&self.subscribers).remove(&client.id);
            }
            _ => return Flow::Unsupported,
        }
        Flow::Continue
    }
}
