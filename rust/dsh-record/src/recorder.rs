//! `Recorder`: one run written to an MCAP file, off the schemas' path.
//!
//! A sample only copies: the robot's readings, the trace's decisions since the last sample
//! and, less often, the hierarchy, navigate's plan and a camera frame, and hands them to the
//! writer's thread (`writer`) as one item, which encodes and writes them; when it falls
//! `backlog` samples behind, wall-clock samples are dropped and counted, so a slow disk never
//! delays a schema turn. Samples are
//! taken by the runtime as an observer (`dsh_core::Observer`): under the wall clock by the
//! lane when it is about to sleep (no thread of the recorder's own to wake ten times a
//! second), under the virtual clock each time the clock passes a sample's time, so the
//! samples fall at the same simulated times in every run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::mpsc::{SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use dsh_base::lock_ignoring_poison;
use dsh_core::{ClockKind, Event, Observer, SchemaInfo, Time, Watch};

use crate::error::RecordError;
use crate::messages;
use crate::profile::Profile;
use crate::source::{Source, Want};
use crate::writer::{Busy, Item, Queue, Sample, Stats, Writer};

/// How often what, and where to find navigate.
#[derive(Clone, Debug)]
pub struct Options {
    /// Robot readings per second (10: the Pioneer's cycle).
    pub rate: f64,
    /// Laser scans per second (0: none); at most `rate`, and `rate` when None. The scan's 181
    /// rays are the most of a sample's cost after a camera frame.
    pub laser_rate: Option<f64>,
    /// Hierarchy snapshots (with navigate's plan) per second; at most `rate`.
    pub hierarchy_rate: f64,
    /// Camera frames per second (0: none); at most `rate`. A frame costs as much as a few
    /// seconds of everything else: rendering a 320 x 240 view takes ~0.2 ms, encoding it as
    /// JPEG ~0.4 ms (whatever the quality), so one every 5 s by default.
    pub camera_rate: f64,
    /// The schema whose `goal` parameter and `route` stimulus are the plan.
    pub navigate: String,
    /// Samples the writer may fall behind before samples are dropped.
    pub backlog: usize,
    pub jpeg_quality: u8,
    /// Written once, as the file's `dsh` metadata record.
    pub metadata: BTreeMap<String, String>,
    /// How the messages are encoded: JSON (the default) or ROS 2.
    pub profile: Profile,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            rate: 10.0,
            laser_rate: None,
            hierarchy_rate: 2.5,
            camera_rate: 0.2,
            navigate: "navigate".into(),
            backlog: 1000,
            jpeg_quality: 80,
            metadata: BTreeMap::new(),
            profile: Profile::Json,
        }
    }
}

impl Options {
    pub fn validate(&self) -> Result<(), RecordError> {
        self.check().map_err(RecordError::Invalid)
    }

    fn check(&self) -> Result<(), String> {
        if !(0.5..=100.0).contains(&self.rate) {
            return Err(format!(
                "rate must be between 0.5 and 100 Hz, not {}",
                self.rate
            ));
        }
        let within = |r: f64| r.is_finite() && r <= self.rate;
        if !(within(self.hierarchy_rate) && self.hierarchy_rate > 0.0) {
            return Err(format!(
                "hierarchy_rate must be above 0 and at most rate ({}), not {}",
                self.rate, self.hierarchy_rate
            ));
        }
        // The rates that may be 0 (none of it).
        let none_or_within = |name: &str, r: f64| {
            if within(r) && r >= 0.0 {
                Ok(())
            } else {
                Err(format!(
                    "{name} must be between 0 and rate ({}), not {r}",
                    self.rate
                ))
            }
        };
        if let Some(laser) = self.laser_rate {
            none_or_within("laser_rate", laser)?;
        }
        none_or_within("camera_rate", self.camera_rate)?;
        if !(1..=100).contains(&self.jpeg_quality) {
            return Err(format!(
                "jpeg_quality must be 1..100, not {}",
                self.jpeg_quality
            ));
        }
        if self.backlog == 0 {
            return Err("backlog must be at least 1".into());
        }
        Ok(())
    }
}

/// navigate's goal and route.
type Plan = (Option<(f64, f64)>, Option<Vec<(f64, f64)>>);

/// The recorder's copying side.
struct Sampler {
    watch: Watch,
    source: Box<dyn Source>,
    items: Option<SyncSender<Item>>,
    queue: Arc<Queue>,
    backlog: usize,
    /// Virtual clock: wait for room rather than drop a sample, so that two recordings of a
    /// program are equal (nothing is late under a clock that waits for everyone).
    wait_for_room: bool,
    stats: Arc<Stats>,
    navigate: String,
    metadata: Option<BTreeMap<String, String>>,
    period: Duration,
    hierarchy_every: u64,
    laser_every: u64,
    camera_every: u64,
    start: Time,
    /// The number of the next sample: it is due at `start + tick * period`.
    tick: u64,
    /// The trace's next sequence number to read.
    seq: u64,
    /// navigate's goal and route as last written.
    last_plan: Option<Plan>,
    read_errors: u64,
}

impl Sampler {
    /// Takes a sample now (the runtime runs it when one is due, or nearly); returns when the
    /// next one is due. None once the recorder is closed.
    fn sample(&mut self) -> Option<Time> {
        self.items.as_ref()?;
        let now = self.watch.now();
        // The sample due (the lane may run it a little early); when a busy machine ran it more
        // than a period late, the ones missed are skipped, not taken in a burst.
        let elapsed = if now > self.start {
            now.since(self.start)
        } else {
            Duration::ZERO
        };
        let late = (elapsed.as_secs_f64() / self.period.as_secs_f64()) as u64;
        let tick = self.tick.max(late);
        self.tick = tick + 1;
        let t = now.as_secs_f64();
        let mut sample = Sample {
            t,
            map: None,
            events: self.events(),
            hierarchy: None,
            plan: None,
            reading: None,
        };
        if let Some(metadata) = self.metadata.take() {
            let mounts = self.source.sonar_mounts();
            let model = self.source.model().map(Box::new);
            self.send(Item::Begin {
                metadata,
                mounts,
                model,
            });
            sample.map = self.source.map();
        }
        if tick.is_multiple_of(self.hierarchy_every) {
            let mut schemas = self.watch.hierarchy();
            sample.plan = self.plan(t, &schemas);
            // The writer's thread must never hold (nor drop) a host object.
            for s in &mut schemas {
                for v in s.params.values_mut() {
                    if !v.is_plain() {
                        *v = v.for_trace();
                    }
                }
            }
            sample.hierarchy = Some(schemas);
        }
        if !self.watch.is_stopped() {
            let on = |every: u64| every > 0 && tick.is_multiple_of(every);
            let want = Want {
                laser: on(self.laser_every),
                camera: on(self.camera_every),
            };
            match self.source.read(want) {
                Ok(reading) => sample.reading = Some(reading),
                Err(e) => {
                    self.read_errors += 1;
                    self.stats.errors.fetch_add(1, Ordering::Relaxed);
                    if self.read_errors == 1 {
                        dsh_base::log::warn!("dsh-record", "cannot read the robot: {e}");
                    }
                }
            }
        }
        // One item a sample: each send touches memory the writer's thread shares.
        self.send(Item::Sample(Box::new(sample)));
        Some(self.start + self.period * u32::try_from(self.tick).unwrap_or(u32::MAX))
    }

    /// The trace's decisions since the last sample (iterations are left out: one per turn).
    fn events(&mut self) -> Vec<Event> {
        let events = self.watch.decisions_since(self.seq);
        if let Some(last) = events.last() {
            self.seq = last.seq + 1;
        }
        events
    }

    /// navigate's plan, encoded, when it changed since the last written.
    fn plan(&mut self, t: f64, schemas: &[SchemaInfo]) -> Option<String> {
        let nav = schemas.iter().find(|s| *s.name == *self.navigate)?;
        let goal = nav.params.get("goal").and_then(messages::goal_of);
        let route = match self.watch.stimulus(&self.navigate, "route") {
            Ok(Some((value, _))) => messages::route_of(&value),
            _ => None,
        };
        let unchanged = self
            .last_plan
            .as_ref()
            .is_some_and(|(g, r)| *g == goal && *r == route);
        if unchanged {
            return None;
        }
        let encoded = messages::plan(t, goal, route.as_deref());
        self.last_plan = Some((goal, route));
        Some(encoded)
    }

    fn send(&mut self, item: Item) {
        let Some(items) = &self.items else {
            return;
        };
        self.queue.pushing(self.backlog);
        let sent = if self.wait_for_room {
            items
                .send(item)
                .map_err(|e| TrySendError::Disconnected(e.0))
        } else {
            items.try_send(item)
        };
        match sent {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                self.queue.not_pushed();
                self.stats.dropped.fetch_add(1, Ordering::Relaxed);
            }
            Err(TrySendError::Disconnected(_)) => {
                self.queue.not_pushed();
                self.items = None;
            }
        }
    }
}

/// The sampler as the runtime's observer.
struct Sampling(Arc<Mutex<Sampler>>);

impl Observer for Sampling {
    fn observe(&self, _now: Time) -> Option<Time> {
        let start = Busy::start();
        let mut sampler = lock_ignoring_poison(&self.0);
        let next = sampler.sample();
        sampler.stats.busy_since(start);
        next
    }
}

/// A run being recorded into an MCAP file.
pub struct Recorder {
    path: PathBuf,
    topics: Vec<&'static str>,
    sampler: Arc<Mutex<Sampler>>,
    queue: Arc<Queue>,
    stats: Arc<Stats>,
    writer: Option<JoinHandle<Result<(), RecordError>>>,
}

impl Recorder {
    /// Creates `path`, starts the writer and has the runtime take samples from its time now.
    pub fn create(
        path: &Path,
        watch: Watch,
        source: Box<dyn Source>,
        options: Options,
    ) -> Result<Recorder, RecordError> {
        options.validate()?;
        let topics = options.profile.topics();
        let stats = Arc::new(Stats::new(topics.len()));
        let writer = Writer::create(path, options.profile, options.jpeg_quality, stats.clone())?;
        let (items, received) = sync_channel(options.backlog);
        let queue = Arc::new(Queue::default());
        let for_writer = queue.clone();
        let writer = std::thread::Builder::new()
            .name("dsh-record".into())
            .spawn(move || writer.run(received, for_writer))
            .map_err(RecordError::Thread)?;
        let every = |rate: f64| {
            if rate > 0.0 {
                (options.rate / rate).round().max(1.0) as u64
            } else {
                0
            }
        };
        let sampler = Sampler {
            start: watch.now(),
            wait_for_room: watch.clock() == ClockKind::Virtual,
            queue: queue.clone(),
            backlog: options.backlog,
            watch: watch.clone(),
            source,
            items: Some(items),
            stats: stats.clone(),
            navigate: options.navigate.clone(),
            metadata: Some(options.metadata.clone()),
            period: Duration::from_secs_f64(1.0 / options.rate),
            hierarchy_every: every(options.hierarchy_rate),
            tick: 0,
            laser_every: every(options.laser_rate.unwrap_or(options.rate)),
            camera_every: every(options.camera_rate),
            seq: 0,
            last_plan: None,
            read_errors: 0,
        };
        let first = sampler.start;
        let sampler = Arc::new(Mutex::new(sampler));
        let recorder = Recorder {
            path: path.to_path_buf(),
            topics,
            sampler: sampler.clone(),
            queue,
            stats,
            writer: Some(writer),
        };
        // On failure (a stopped runtime) the recorder drops here, which finishes the file.
        watch
            .observe(Arc::new(Sampling(sampler)), first)
            .map_err(|e| RecordError::Invalid(e.to_string()))?;
        Ok(recorder)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Messages written so far per topic.
    pub fn counts(&self) -> Vec<(&'static str, u64)> {
        self.topics
            .iter()
            .zip(&self.stats.written)
            .map(|(&topic, n)| (topic, n.load(Ordering::Relaxed)))
            .collect()
    }

    /// Samples dropped because the writer fell behind (a slow disk).
    pub fn dropped(&self) -> u64 {
        self.stats.dropped.load(Ordering::Relaxed)
    }

    /// CPU time spent so far taking samples (on the runtime's lane) and encoding and writing
    /// them (on the writer's thread): what recording costs, as a share of the run's time.
    pub fn busy(&self) -> Duration {
        Duration::from_nanos(self.stats.busy_ns.load(Ordering::Relaxed))
    }

    /// Samples or messages that could not be read, encoded or written.
    pub fn errors(&self) -> u64 {
        self.stats.errors.load(Ordering::Relaxed)
    }

    /// Stops sampling, writes what is queued and the file's summary and index.
    /// Idempotent; the first call reports a failure to finish the file.
    pub fn close(&mut self) -> Result<(), RecordError> {
        let Some(writer) = self.writer.take() else {
            return Ok(());
        };
        // No more samples (the runtime's next look finds the recorder done); the writer writes
        // what is queued, then finishes the file.
        lock_ignoring_poison(&self.sampler).items = None;
        self.queue.close();
        writer
            .join()
            .map_err(|_| RecordError::Write("the recording thread panicked".into()))?
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.close();
    }
}
