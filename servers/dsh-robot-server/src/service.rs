//! What otos clients' messages mean: subscriptions go to the hub, motor commands to the
//! arbiter, goodbye ends the session; anything else valid is unsupported here.
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

use dsh_base::lock_ignoring_poison;
use dsh_net::server::{ClientId, Flow, Outbox, Service};
use dsh_proto::jde::Message;

use crate::hub::{Hub, OTOS_STREAMS};
use crate::motors::Motors;

/// The otos service shared by every client session.
pub struct Otos {
    pub hub: Hub,
    pub motors: Mutex<Motors>,
}

impl Otos {
    pub fn new(motors: Motors) -> Arc<Otos> {
        Arc::new(Otos {
            hub: Hub::default(),
            motors: Mutex::new(motors),
        })
    }

    pub fn motors(&self) -> MutexGuard<'_, Motors> {
        lock_ignoring_poison(&self.motors)
    }
}

impl Service for Otos {
    type Client = ClientId;

    fn connected(&self, id: ClientId, _name: &str, outbox: Outbox) -> ClientId {
        self.hub.join(id, outbox);
        id
    }

    fn message(&self, id: &mut ClientId, message: Message) -> Flow {
        let id = *id;
        match message {
            Message::Subscribe(s) | Message::Unsubscribe(s) if !OTOS_STREAMS.contains(&s) => {
                Flow::Unsupported
            }
            Message::Subscribe(s) => {
                self.hub.subscribe(id, s, true);
                Flow::Continue
            }
            Message::Unsubscribe(s) => {
                self.hub.subscribe(id, s, false);
                Flow::Continue
            }
            Message::DriveSpeed { v_mm_s, .. } => {
                self.motors().drive(id, v_mm_s, Instant::now());
                Flow::Continue
            }
            Message::SteerSpeed { w_deg_s, .. } => {
                self.motors().steer(id, w_deg_s, Instant::now());
                Flow::Continue
            }
            Message::Limp => {
                self.motors().limp();
                Flow::Continue
            }
            Message::Goodbye => Flow::Goodbye,
            _ => Flow::Unsupported,
        }
    }

    fn disconnected(&self, id: ClientId) {
        self.hub.leave(id);
        self.motors().leave(id);
    }
}
