//! The schema runtime of Dynamic Schema Hierarchies (Cañas & Matellán, 2002).
//!
//! Schemas are iterative, suspendable flows of execution, each with its own period, parked
//! while SLEPT (no timer entry, no CPU). Their turns are tasks: a lane runs the due turns of
//! many schemas back to back on one thread, and a schema that blocks gets a thread of its own.
//! Perceptual schemas publish timestamped stimuli; motor schemas compete in
//! levels (the children woken by one parent): each child iteration evaluates the activation
//! region its parent gave it, and the one child whose region matches becomes ACTIVE. On
//! overlap or absence the parent's arbitration decides, or escalates upwards. Only ACTIVE
//! motor schemas run their body, and leaving ACTIVE releases the subtree they woke.
//!
//! Two clocks share one schedule: the wall clock, and a virtual clock under which the thread
//! calling [`Runtime::run`] takes the due turns itself, one at a time, in order of due time
//! then schema id, so that runs are deterministic. Every decision lands in a trace.

mod area;
mod board;
mod conflict;
mod context;
mod cpu_time;
mod error;
mod exec;
mod host;
mod names;
mod observe;
mod pool;
mod repeats;
mod runtime;
mod schedule;
mod schema;
mod shared;
mod state;
mod time;
mod timer_slack;
mod trace;
mod trigger;
mod turn;
mod value;
mod watch;

pub use area::{Area, Stimulus};
pub use conflict::{Competition, Sibling, Situation, compete, default_rule};
pub use context::{Context, WeakContext};
pub use cpu_time::thread_cpu_time;
pub use error::{CallbackError, Error, Result};
pub use host::{Host, NoHost, measure_reacquire};
pub use observe::Observer;
pub use pool::WakeOptions;
pub use runtime::{Placement, RunWaker, Runtime};
pub use schema::{CallbackResult, Conflict, Decision, Region, Schema};
pub use shared::{ClockKind, ErrorReport, Executor};
pub use state::{Kind, State};
pub use time::{Time, period_from_secs};
pub use timer_slack::{set as set_timer_slack, tighten as tighten_timer_slack};
pub use trace::{Arbitration, Event, EventKind, Name, WallTiming};
pub use trigger::Trigger;
pub use value::{FloatArray, Opaque, Value, write_json_str};
pub use watch::{SchemaInfo, Watch};
