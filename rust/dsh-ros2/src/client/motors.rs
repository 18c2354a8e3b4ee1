//! The commander of a ROS 2 robot: publishes `cmd_vel` on each new command, and resends the
//! last one every period while it moves the robot (or just changed), since a ROS 2 base stops
//! on its own when commands stop (diff_drive_controller's `cmd_vel_timeout`, our simulator's
//! watchdog). A volatile writer also drops what it sends before the robot's reader matched,
//! so resending is what gets the first command through.
use std::sync::{Arc, Condvar, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use dsh_base::{ignoring_poison, lock_ignoring_poison};
use dsh_ros2_msgs::{Header, Twist, TwistStamped};
use ros2_client::dds::Publisher;

use super::stamp_now;
use crate::error::{Error, Result};

/// How long a stop keeps being resent after it was given, so it reaches the robot.
const STOP_RESEND: Duration = Duration::from_millis(500);

pub(super) enum CmdPublisher {
    Plain(Publisher<Twist>),
    Stamped(Publisher<TwistStamped>),
}

impl CmdPublisher {
    fn publish(&self, v: f64, w: f64) -> bool {
        let twist = Twist::planar(v, w);
        match self {
            Self::Plain(p) => p.publish(twist).is_ok(),
            Self::Stamped(p) => p
                .publish(TwistStamped {
                    header: Header::new(stamp_now(), "base_link"),
                    twist,
                })
                .is_ok(),
        }
    }
}

#[derive(Default)]
struct State {
    command: (f64, f64),
    changed: Option<Instant>,
    fresh: bool,
    stop: bool,
    sent: u64,
    failed: u64,
}

pub(super) struct Motors {
    state: Arc<(Mutex<State>, Condvar)>,
    thread: Option<JoinHandle<()>>,
}

impl Motors {
    pub(super) fn start(publisher: CmdPublisher, period: Duration) -> Result<Motors> {
        let state = Arc::new((Mutex::new(State::default()), Condvar::new()));
        let shared = Arc::clone(&state);
        let thread = thread::Builder::new()
            .name("dsh-ros2-motors".into())
            .spawn(move || run(&publisher, &shared, period))
            .map_err(|e| Error::Dds(format!("cannot start the motors' thread: {e}")))?;
        Ok(Motors {
            state,
            thread: Some(thread),
        })
    }

    pub(super) fn drive(&self, v: f64, w: f64) {
        let (lock, wake) = &*self.state;
        let mut s = lock_ignoring_poison(lock);
        if s.command != (v, w) {
            s.changed = Some(Instant::now());
        }
        s.command = (v, w);
        s.fresh = true;
        wake.notify_one();
    }

    /// The last command and how long ago it last changed (None: never given).
    pub(super) fn command(&self) -> ((f64, f64), Option<Duration>) {
        let s = lock_ignoring_poison(&self.state.0);
        (s.command, s.changed.map(|at| at.elapsed()))
    }

    /// Commands sent and sends that failed (a full window).
    pub(super) fn counts(&self) -> (u64, u64) {
        let s = lock_ignoring_poison(&self.state.0);
        (s.sent, s.failed)
    }
}

fn run(publisher: &CmdPublisher, state: &(Mutex<State>, Condvar), period: Duration) {
    let (lock, wake) = state;
    let mut s = lock_ignoring_poison(lock);
    loop {
        if !s.fresh && !s.stop {
            s = ignoring_poison(wake.wait_timeout(s, period)).0;
        }
        if s.stop {
            return;
        }
        let moving = s.command != (0.0, 0.0);
        let recent = s.changed.is_some_and(|at| at.elapsed() < STOP_RESEND);
        if s.fresh || moving || recent {
            s.fresh = false;
            let (v, w) = s.command;
            // Published without the lock, so `drive` never waits on the middleware.
            drop(s);
            let ok = publisher.publish(v, w);
            s = lock_ignoring_poison(lock);
            if ok {
                s.sent += 1;
            } else {
                s.failed += 1;
            }
        }
    }
}

impl Drop for Motors {
    fn drop(&mut self) {
        {
            let (lock, wake) = &*self.state;
            lock_ignoring_poison(lock).stop = true;
            wake.notify_one();
        }
        if let Some(t) = self.thread.take() {
            t.join().ok();
        }
    }
}
