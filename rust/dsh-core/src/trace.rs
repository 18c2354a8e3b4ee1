//! The trace: every state change, arbitration, parameter change, iteration and error.
//!
//! Each event has a deterministic part (sequence number, runtime time, what happened) and an
//! optional `wall` part with wall-clock measurements, so two virtual-clock runs of the same
//! program can be compared by dropping `wall`.
//!
//! [`Event::write_json`] is the one serializer: the JSON Lines file writes its output, and the
//! Python binding's `Runtime.trace()` decodes the same text, so both have the same fields in the
//! same units. Every time (`t`, `period`, `wall.lateness`, `wall.duration`, `wall.gil_wait`) is
//! in seconds; stimuli of an arbitration are `[schema, key, value]` lists.

use std::collections::VecDeque;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use crate::conflict::Situation;
use crate::state::State;
use crate::time::Time;
use crate::value::{Value, write_json_str};

/// One entry of the trace.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    pub seq: u64,
    pub t: Time,
    pub kind: EventKind,
    pub wall: Option<WallTiming>,
}

/// Wall-clock measurements of one iteration; not reproducible, kept apart.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct WallTiming {
    /// How late the iteration started against its due time (wall clock only).
    pub lateness: Duration,
    pub duration: Duration,
    /// Time spent waiting to re-acquire the interpreter before the iteration.
    pub gil_wait: Duration,
}

pub type Name = Arc<str>;

#[derive(Clone, Debug, PartialEq)]
pub enum EventKind {
    State {
        schema: Name,
        from: State,
        to: State,
        by: Option<Name>,
    },
    Arbitration(Box<Arbitration>),
    Param {
        schema: Name,
        by: Option<Name>,
        key: String,
        value: Value,
    },
    Period {
        schema: Name,
        by: Option<Name>,
        period: Duration,
    },
    /// A parent gave a child a new declarative activation region (as text).
    Region {
        schema: Name,
        by: Option<Name>,
        region: String,
    },
    Iteration {
        schema: Name,
    },
    /// Wall clock: an iteration took longer than the schema's period (its `wall` part has the
    /// duration). Later turns start late rather than pile up.
    Overrun {
        schema: Name,
        period: Duration,
    },
    Error {
        schema: Name,
        callback: &'static str,
        message: String,
        traceback: String,
    },
}

/// A fine-grained arbitration: the situation, who competed, and who decided what.
#[derive(Clone, Debug, PartialEq)]
pub struct Arbitration {
    pub level: Name,
    pub situation: Situation,
    pub reporter: Name,
    pub candidates: Vec<Name>,
    /// Each child of the level with its activation-region value.
    pub regions: Vec<(Name, bool)>,
    /// Scalar stimuli of the perceptual schemas the parent holds: (schema, key, value).
    pub stimuli: Vec<(Name, String, Value)>,
    pub decision: Option<Name>,
    /// The schema whose arbitration decided, or "default" for the default rules.
    pub decider: Name,
    /// The schemas that escalated the conflict on its way to the decider.
    pub escalated_by: Vec<Name>,
}

/// The event store plus an optional JSON Lines sink. Routine events (iterations) and decisions
/// (everything else) are kept in two rings: a long run keeps its recent iterations and far more
/// of its decisions, the oldest of each dropped (and counted) first, in O(1).
pub(crate) struct Trace {
    routine: VecDeque<Event>,
    decisions: VecDeque<Event>,
    routine_capacity: usize,
    decision_capacity: usize,
    /// Events dropped from memory: (decisions, iterations).
    dropped: (u64, u64),
    next_seq: u64,
    sink: Option<BufWriter<File>>,
    sink_error: Option<String>,
}

impl Trace {
    pub fn new(decision_capacity: usize, routine_capacity: usize) -> Trace {
        Trace {
            routine: VecDeque::new(),
            decisions: VecDeque::new(),
            routine_capacity: routine_capacity.max(1),
            decision_capacity: decision_capacity.max(1),
            dropped: (0, 0),
            next_seq: 0,
            sink: None,
            sink_error: None,
        }
    }

    pub fn push(&mut self, t: Time, kind: EventKind, wall: Option<WallTiming>) {
        let event = Event {
            seq: self.next_seq,
            t,
            kind,
            wall,
        };
        self.next_seq += 1;
        if let Some(sink) = &mut self.sink {
            let mut line = event.to_json();
            line.push('\n');
            if let Err(e) = sink.write_all(line.as_bytes()) {
                self.sink_error = Some(e.to_string());
                self.sink = None;
            }
        }
        let (ring, capacity, dropped) = match event.kind {
            EventKind::Iteration { .. } => (
                &mut self.routine,
                self.routine_capacity,
                &mut self.dropped.1,
            ),
            _ => (
                &mut self.decisions,
                self.decision_capacity,
                &mut self.dropped.0,
            ),
        };
        if ring.len() >= capacity {
            // Keep the newest: the live view wants the present, and the file has the rest.
            ring.pop_front();
            *dropped += 1;
        }
        ring.push_back(event);
    }

    /// Events with `seq >= since`, oldest first.
    pub fn since(&self, since: u64) -> Vec<Event> {
        let (mut a, mut b) = (
            tail(&self.routine, since).peekable(),
            tail(&self.decisions, since).peekable(),
        );
        let mut out = Vec::with_capacity(a.len() + b.len());
        loop {
            let next = match (a.peek(), b.peek()) {
                (Some(x), Some(y)) if x.seq < y.seq => a.next(),
                (Some(_), Some(_)) | (None, Some(_)) => b.next(),
                (Some(_), None) => a.next(),
                (None, None) => return out,
            };
            out.extend(next.cloned());
        }
    }

    /// Events other than iterations with `seq >= since`, oldest first.
    pub fn decisions_since(&self, since: u64) -> Vec<Event> {
        tail(&self.decisions, since).cloned().collect()
    }

    /// Events dropped from memory so far: (decisions, iterations).
    pub fn dropped(&self) -> (u64, u64) {
        self.dropped
    }

    /// Writes every stored event to `path` and keeps appending new ones until `close_sink`.
    pub fn write_to(&mut self, path: &Path) -> std::io::Result<()> {
        let mut sink = BufWriter::new(File::create(path)?);
        for event in &self.since(0) {
            sink.write_all(event.to_json().as_bytes())?;
            sink.write_all(b"\n")?;
        }
        self.sink = Some(sink);
        self.sink_error = None;
        Ok(())
    }

    /// Flushes the sink; reports the first write error met since it was opened.
    pub fn flush(&mut self) -> std::result::Result<(), String> {
        if let Some(sink) = &mut self.sink {
            sink.flush().map_err(|e| e.to_string())?;
        }
        match self.sink_error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// The events of `ring` with `seq >= since`.
fn tail(ring: &VecDeque<Event>, since: u64) -> std::collections::vec_deque::Iter<'_, Event> {
    // Observers poll for the few events since their last look: count those from the back
    // (a binary search over a full ring misses the cache at every probe; it cost a recording
    // more than encoding the events did), and search only when there are many.
    const FEW: usize = 32;
    let back = ring
        .iter()
        .rev()
        .take(FEW)
        .take_while(|e| e.seq >= since)
        .count();
    let start = if back < FEW.min(ring.len()) {
        ring.len() - back
    } else {
        ring.partition_point(|e| e.seq < since)
    };
    ring.range(start..)
}

fn push_field(out: &mut String, key: &str) {
    out.push(',');
    write_json_str(out, key);
    out.push(':');
}

fn push_str_field(out: &mut String, key: &str, value: &str) {
    push_field(out, key);
    write_json_str(out, value);
}

fn push_names(out: &mut String, key: &str, names: &[Name]) {
    push_field(out, key);
    out.push('[');
    for (i, n) in names.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        write_json_str(out, n);
    }
    out.push(']');
}

fn push_opt_name(out: &mut String, key: &str, name: &Option<Name>) {
    match name {
        Some(n) => push_str_field(out, key, n),
        None => {
            push_field(out, key);
            out.push_str("null");
        }
    }
}

/// A time in seconds, as `t` and `period` are written (the shortest text that reads back the
/// same float).
fn push_secs_field(out: &mut String, key: &str, d: Duration) {
    push_field(out, key);
    let _ = write!(out, "{:?}", d.as_secs_f64());
}

impl Event {
    /// The event type as it appears in the JSON `type` field.
    pub fn type_name(&self) -> &'static str {
        match &self.kind {
            EventKind::State { .. } => "state",
            EventKind::Arbitration(_) => "arbitration",
            EventKind::Param { .. } => "param",
            EventKind::Period { .. } => "period",
            EventKind::Region { .. } => "region",
            EventKind::Iteration { .. } => "iteration",
            EventKind::Overrun { .. } => "overrun",
            EventKind::Error { .. } => "error",
        }
    }

    /// One JSON object, without a trailing newline.
    pub fn to_json(&self) -> String {
        let mut out = String::with_capacity(128);
        self.write_json(&mut out);
        out
    }

    /// Appends the event as one JSON object (no newline): the trace's one serializer.
    pub fn write_json(&self, out: &mut String) {
        let _ = write!(
            out,
            "{{\"seq\":{},\"t\":{:?}",
            self.seq,
            self.t.as_secs_f64()
        );
        push_str_field(out, "type", self.type_name());
        match &self.kind {
            EventKind::State {
                schema,
                from,
                to,
                by,
            } => {
                push_str_field(out, "schema", schema);
                push_str_field(out, "from", from.as_str());
                push_str_field(out, "to", to.as_str());
                push_opt_name(out, "by", by);
            }
            EventKind::Arbitration(a) => {
                push_str_field(out, "level", &a.level);
                push_str_field(out, "situation", a.situation.as_str());
                push_str_field(out, "reporter", &a.reporter);
                push_names(out, "candidates", &a.candidates);
                push_field(out, "regions");
                out.push('{');
                for (i, (n, v)) in a.regions.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    write_json_str(out, n);
                    out.push_str(if *v { ":true" } else { ":false" });
                }
                out.push('}');
                push_field(out, "stimuli");
                out.push('[');
                for (i, (s, k, v)) in a.stimuli.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    out.push('[');
                    write_json_str(out, s);
                    out.push(',');
                    write_json_str(out, k);
                    out.push(',');
                    v.write_json(out);
                    out.push(']');
                }
                out.push(']');
                push_opt_name(out, "decision", &a.decision);
                push_str_field(out, "decider", &a.decider);
                push_names(out, "escalated_by", &a.escalated_by);
            }
            EventKind::Param {
                schema,
                by,
                key,
                value,
            } => {
                push_str_field(out, "schema", schema);
                push_opt_name(out, "by", by);
                push_str_field(out, "key", key);
                push_field(out, "value");
                value.write_json(out);
            }
            EventKind::Period { schema, by, period } => {
                push_str_field(out, "schema", schema);
                push_opt_name(out, "by", by);
                push_secs_field(out, "period", *period);
            }
            EventKind::Region { schema, by, region } => {
                push_str_field(out, "schema", schema);
                push_opt_name(out, "by", by);
                push_str_field(out, "region", region);
            }
            EventKind::Iteration { schema } => push_str_field(out, "schema", schema),
            EventKind::Overrun { schema, period } => {
                push_str_field(out, "schema", schema);
                push_secs_field(out, "period", *period);
            }
            EventKind::Error {
                schema,
                callback,
                message,
                traceback,
            } => {
                push_str_field(out, "schema", schema);
                push_str_field(out, "callback", callback);
                push_str_field(out, "message", message);
                push_str_field(out, "traceback", traceback);
            }
        }
        if let Some(w) = &self.wall {
            push_field(out, "wall");
            out.push('{');
            write_json_str(out, "lateness");
            let _ = write!(out, ":{:?}", w.lateness.as_secs_f64());
            push_secs_field(out, "duration", w.duration);
            push_secs_field(out, "gil_wait", w.gil_wait);
            out.push('}');
        }
        out.push('}');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_event_json() {
        let mut tr = Trace::new(10, 10);
        tr.push(
            Time::from_secs_f64(0.5),
            EventKind::State {
                schema: "stop".into(),
                from: State::Checking,
                to: State::Active,
                by: None,
            },
            None,
        );
        assert_eq!(
            tr.since(0)[0].to_json(),
            r#"{"seq":0,"t":0.5,"type":"state","schema":"stop","from":"CHECKING","to":"ACTIVE","by":null}"#
        );
    }

    #[test]
    fn wall_timing_is_in_seconds_as_every_other_time() {
        let mut tr = Trace::new(10, 10);
        let wall = WallTiming {
            lateness: Duration::from_micros(250),
            duration: Duration::from_millis(3),
            gil_wait: Duration::ZERO,
        };
        tr.push(
            Time::from_secs_f64(2.0),
            EventKind::Iteration { schema: "a".into() },
            Some(wall),
        );
        assert_eq!(
            tr.since(0)[0].to_json(),
            r#"{"seq":0,"t":2.0,"type":"iteration","schema":"a","wall":{"lateness":0.00025,"duration":0.003,"gil_wait":0.0}}"#
        );
    }

    #[test]
    fn decisions_since_any_sequence_number_are_those_at_or_after_it() {
        // Decisions between iterations (gaps in their numbers), a ring that has dropped some:
        // the look from the back and the binary search agree with a plain filter everywhere.
        let mut tr = Trace::new(150, 10);
        for i in 0..300u64 {
            let kind = if i % 3 == 0 {
                EventKind::Iteration { schema: "a".into() }
            } else {
                EventKind::Period {
                    schema: "a".into(),
                    by: None,
                    period: Duration::from_millis(i),
                }
            };
            tr.push(Time(i), kind, None);
        }
        let all: Vec<u64> = tr.decisions_since(0).iter().map(|e| e.seq).collect();
        assert_eq!(all.len(), 150);
        for since in 0..=310 {
            let got: Vec<u64> = tr.decisions_since(since).iter().map(|e| e.seq).collect();
            let want: Vec<u64> = all.iter().copied().filter(|&s| s >= since).collect();
            assert_eq!(got, want, "since {since}");
        }
    }

    #[test]
    fn capacity_keeps_the_newest_events_and_counts_the_rest() {
        let mut tr = Trace::new(100, 4);
        for i in 0..10u64 {
            tr.push(Time(i), EventKind::Iteration { schema: "a".into() }, None);
        }
        let kept = tr.since(0);
        assert_eq!(kept.len(), 4);
        assert_eq!(kept.last().map(|e| e.seq), Some(9));
        assert_eq!(tr.dropped(), (0, 6));
        assert_eq!(tr.since(8).len(), 2);
    }

    #[test]
    fn iterations_do_not_push_decisions_out_and_the_merge_keeps_the_order() {
        let mut tr = Trace::new(100, 2);
        let state = |to| EventKind::State {
            schema: "a".into(),
            from: State::Checking,
            to,
            by: None,
        };
        tr.push(Time(0), state(State::Ready), None);
        for i in 1..50u64 {
            tr.push(Time(i), EventKind::Iteration { schema: "a".into() }, None);
        }
        tr.push(Time(50), state(State::Active), None);
        let seqs: Vec<u64> = tr.since(0).iter().map(|e| e.seq).collect();
        assert_eq!(
            seqs,
            [0, 48, 49, 50],
            "both decisions kept, the last two iterations"
        );
        assert_eq!(tr.since(49).len(), 2);
        assert_eq!(tr.dropped(), (0, 47));
    }
}
