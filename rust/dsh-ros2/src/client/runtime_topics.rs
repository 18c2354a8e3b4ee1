//! `dsh/hierarchy` and `dsh/trace`: the schema hierarchy of the runtime a ROS 2 robot is
//! attached to, as JSON in `std_msgs/String`, for `ros2 topic echo`, Foxglove and bags.
//!
//! The runtime itself takes the turns of this (it is a `dsh_core::Observer`): under the wall
//! clock its lane, when it is about to sleep, so no schema turn waits for it. Each look
//! publishes the trace's decisions since the last (iterations left out: one per turn), one
//! message per event as the trace's JSON Lines have it, and every `HIERARCHY_PERIOD` the
//! hierarchy as a recording's `/dsh/hierarchy` has it.
use std::sync::{Arc, Mutex, Weak};
use std::time::Duration;

use dsh_base::lock_ignoring_poison;
use dsh_core::{Observer, Time, Watch};
use dsh_ros2_msgs::StringMsg;
use ros2_client::Node;
use ros2_client::dds::Publisher;

use crate::error::{Error, Result};
use crate::{qos, topics};

/// How often the trace's new decisions are published.
const TRACE_PERIOD: Duration = Duration::from_millis(100);
/// How often the hierarchy is (a recording's rate).
const HIERARCHY_PERIOD: Duration = Duration::from_millis(400);

/// The two publishers; the client owns them, the runtime's observer only borrows them while
/// the client lives.
pub(super) struct RuntimeTopics {
    hierarchy: Publisher<StringMsg>,
    trace: Publisher<StringMsg>,
}

impl RuntimeTopics {
    pub(super) fn new(node: &mut Node, namespace: &str) -> Result<RuntimeTopics> {
        Ok(RuntimeTopics {
            // Latched: whoever looks later still sees the hierarchy at once.
            hierarchy: topics::publisher(node, namespace, "dsh/hierarchy", qos::latched())?,
            trace: topics::publisher(node, namespace, "dsh/trace", qos::default())?,
        })
    }

    /// Has `watch`'s runtime publish on these topics until it stops or they are dropped.
    pub(super) fn observe(this: &Arc<RuntimeTopics>, watch: Watch) -> Result<()> {
        let first = watch.now();
        let publishing = Publishing {
            topics: Arc::downgrade(this),
            state: Mutex::new(State {
                seq: 0,
                hierarchy_due: first,
                text: String::new(),
            }),
            watch: watch.clone(),
        };
        watch
            .observe(Arc::new(publishing), first)
            .map_err(|e| Error::Closed(format!("the runtime: {e}")))
    }
}

struct State {
    /// The first trace event not published yet.
    seq: u64,
    hierarchy_due: Time,
    /// The text of the message being written, kept from message to message.
    text: String,
}

struct Publishing {
    topics: Weak<RuntimeTopics>,
    state: Mutex<State>,
    watch: Watch,
}

impl Observer for Publishing {
    fn observe(&self, now: Time) -> Option<Time> {
        let topics = self.topics.upgrade()?;
        if self.watch.is_stopped() {
            return None;
        }
        let mut s = lock_ignoring_poison(&self.state);
        let events = self.watch.decisions_since(s.seq);
        if let Some(last) = events.last() {
            s.seq = last.seq + 1;
        }
        for e in &events {
            s.text.clear();
            e.write_json(&mut s.text);
            // A full window drops the event: the trace is for looking, the runtime has it all.
            topics
                .trace
                .publish(StringMsg {
                    data: s.text.clone(),
                })
                .ok();
        }
        if now >= s.hierarchy_due {
            let mut schemas = self.watch.hierarchy();
            // As the recorder does: nothing here keeps a host object.
            for info in &mut schemas {
                for v in info.params.values_mut() {
                    if !v.is_plain() {
                        *v = v.for_trace();
                    }
                }
            }
            s.text.clear();
            dsh_record::messages::hierarchy(&mut s.text, now.as_secs_f64(), &schemas);
            topics
                .hierarchy
                .publish(StringMsg {
                    data: s.text.clone(),
                })
                .ok();
            s.hierarchy_due = now + HIERARCHY_PERIOD;
        }
        Some(now + TRACE_PERIOD)
    }
}
