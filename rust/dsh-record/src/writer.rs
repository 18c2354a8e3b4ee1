//! The writer's thread: turns what the sampler copied into messages (the profile's: JSON or
//! CDR, JPEG for camera frames) and writes them to the MCAP file, so that neither encoding nor a slow disk ever
//! delays a schema turn. A message that cannot be written is counted and the rest go on.
//!
//! Encoding here rather than on the lane is also cheaper: the lane runs the schemas' code
//! between two samples, so a sample finds the encoders' code and data out of the caches (a
//! trace event cost ~7 us to encode there, ~1.3 us in a batch here).
//!
//! It writes in batches (`Queue`): it wakes every `BATCH` or when the queue is half full, not
//! for every sample: each wake of a sleeping thread costs these machines tens of microseconds,
//! as much as encoding a sample.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use dsh_base::{ignoring_poison, lock_ignoring_poison};

use dsh_core::{Event, SchemaInfo};
use dsh_sim::{Pose, RobotModel};

use crate::error::RecordError;
use crate::json::nanos;
use crate::profile::{Encode, Profile};
use crate::source::{MapGeometry, Reading};

/// What the sampler hands the writer.
pub enum Item {
    /// The first sample's news: the run's metadata and the robot's sonar mounts.
    Begin {
        metadata: BTreeMap<String, String>,
        mounts: Vec<Pose>,
        /// The robot's model, when the source knows it.
        model: Option<Box<RobotModel>>,
    },
    Sample(Box<Sample>),
}

/// What one sample copied at `t`, written here in this order.
pub struct Sample {
    pub t: f64,
    /// The map (the first sample only).
    pub map: Option<MapGeometry>,
    /// The trace's decisions since the last sample.
    pub events: Vec<Event>,
    /// The hierarchy, when one was due (parameters as the trace keeps them: no host object
    /// reaches this thread).
    pub hierarchy: Option<Vec<SchemaInfo>>,
    /// navigate's plan, encoded, when it changed.
    pub plan: Option<String>,
    /// The robot (encoded here, JPEG and all); none once the runtime has stopped.
    pub reading: Option<Reading>,
}

/// How long queued samples may wait for the writer. A wake of the writer costs tens of
/// microseconds on these machines (a tenth of its work at two a second); what waits is at most
/// ten samples, and the file's data is written in 128 kB chunks whatever the batch.
const BATCH: Duration = Duration::from_secs(1);

/// What the sampler and the writer share beside the channel: how full it is, and the bell
/// that wakes the writer early (half full, or closing).
#[derive(Default)]
pub struct Queue {
    queued: AtomicUsize,
    closing: Mutex<bool>,
    bell: Condvar,
}

impl Queue {
    /// An item is going in (counted before it is sent, so the writer never counts below
    /// zero); rings when the queue reaches half of `backlog`.
    pub fn pushing(&self, backlog: usize) {
        if self.queued.fetch_add(1, Ordering::Relaxed) + 1 == backlog.div_ceil(2) {
            self.bell.notify_one();
        }
    }

    /// The item announced by `pushing` did not go in.
    pub fn not_pushed(&self) {
        self.queued.fetch_sub(1, Ordering::Relaxed);
    }

    /// The writer is to write what is queued and finish.
    pub fn close(&self) {
        *lock_ignoring_poison(&self.closing) = true;
        self.bell.notify_one();
    }

    /// Waits for the next batch; true when closing.
    fn wait(&self) -> bool {
        let closing = lock_ignoring_poison(&self.closing);
        if *closing {
            return true;
        }
        let (closing, _) = ignoring_poison(self.bell.wait_timeout(closing, BATCH));
        *closing
    }
}

/// Counts shared with the recorder's owner.
pub struct Stats {
    /// Messages written per channel (the profile's order).
    pub written: Vec<AtomicU64>,
    /// Samples dropped because the writer fell behind.
    pub dropped: AtomicU64,
    /// Messages that could not be encoded or written.
    pub errors: AtomicU64,
    /// CPU time spent taking samples and writing them (ns): what recording costs the process.
    pub busy_ns: AtomicU64,
}

impl Stats {
    /// Nothing counted yet, over `channels` channels.
    pub fn new(channels: usize) -> Stats {
        Stats {
            written: (0..channels).map(|_| AtomicU64::new(0)).collect(),
            dropped: AtomicU64::new(0),
            errors: AtomicU64::new(0),
            busy_ns: AtomicU64::new(0),
        }
    }

    /// Counts the thread's CPU time since `since` as recording's work.
    pub fn busy_since(&self, since: Busy) {
        let spent = since.elapsed();
        let ns = u64::try_from(spent.as_nanos()).unwrap_or(u64::MAX);
        self.busy_ns.fetch_add(ns, Ordering::Relaxed);
    }
}

/// When a piece of recording's work began: the thread's CPU time then (wall time where the
/// platform has no thread CPU clock).
#[derive(Clone, Copy)]
pub struct Busy {
    wall: std::time::Instant,
    cpu: Option<Duration>,
}

impl Busy {
    pub fn start() -> Busy {
        Busy {
            wall: std::time::Instant::now(),
            cpu: dsh_core::thread_cpu_time(),
        }
    }

    fn elapsed(self) -> Duration {
        match (self.cpu, dsh_core::thread_cpu_time()) {
            (Some(then), Some(now)) => now.saturating_sub(then),
            _ => self.wall.elapsed(),
        }
    }
}

pub struct Writer {
    sink: Sink,
    /// The profile's messages of a sample.
    encoder: Box<dyn Encode>,
}

/// The file and its channels: where encoded messages go.
pub(crate) struct Sink {
    mcap: mcap::Writer<BufWriter<File>>,
    channels: Vec<u16>,
    stats: Arc<Stats>,
    /// Per channel, the number of the next message.
    sequence: Vec<u32>,
}

/// Uncompressed bytes per chunk: a chunk is compressed (zstd) and indexed as one.
const CHUNK_BYTES: u64 = 128 * 1024;

impl Writer {
    /// Creates `path` with every channel of `profile` registered.
    pub fn create(
        path: &std::path::Path,
        profile: Profile,
        jpeg_quality: u8,
        stats: Arc<Stats>,
    ) -> Result<Writer, RecordError> {
        let file = File::create(path).map_err(RecordError::Create)?;
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            // The fastest level, on this thread: zstd's worker threads cost more hand-offs
            // than a 128 kB chunk of JSON costs to compress, and level 1 already shrinks it
            // several times over.
            .compression_level(1)
            .compression_threads(0)
            .chunk_size(Some(CHUNK_BYTES))
            .profile(profile.header())
            .library(concat!("dsh ", env!("CARGO_PKG_VERSION")));
        let mut mcap = options
            .create(BufWriter::new(file))
            .map_err(RecordError::write)?;
        let mut schemas: BTreeMap<String, u16> = BTreeMap::new();
        let registrations = profile.channels();
        let mut channels = Vec::with_capacity(registrations.len());
        for c in &registrations {
            let schema = match schemas.get(&c.schema_name) {
                Some(&id) => id,
                None => {
                    let id = mcap
                        .add_schema(&c.schema_name, c.schema_encoding, c.schema_data.as_bytes())
                        .map_err(RecordError::write)?;
                    schemas.insert(c.schema_name.clone(), id);
                    id
                }
            };
            let id = mcap
                .add_channel(schema, c.topic, c.message_encoding, &c.metadata)
                .map_err(RecordError::write)?;
            channels.push(id);
        }
        Ok(Writer {
            sink: Sink {
                mcap,
                sequence: vec![0; channels.len()],
                channels,
                stats,
            },
            encoder: profile.encoder(jpeg_quality),
        })
    }

    /// Writes in batches until closed and the queue is empty (or the sampler's side is gone),
    /// then the file's summary and index: a run that ends by an error still leaves a complete
    /// file.
    pub fn run(mut self, items: Receiver<Item>, queue: Arc<Queue>) -> Result<(), RecordError> {
        loop {
            let closing = queue.wait();
            let batch = Busy::start();
            loop {
                match items.try_recv() {
                    Ok(item) => {
                        queue.queued.fetch_sub(1, Ordering::Relaxed);
                        self.write(item);
                    }
                    Err(TryRecvError::Empty) if !closing => {
                        self.sink.stats.busy_since(batch);
                        break;
                    }
                    Err(_) => {
                        self.sink.mcap.finish().map_err(RecordError::write)?;
                        return Ok(());
                    }
                }
            }
        }
    }

    fn write(&mut self, item: Item) {
        match item {
            Item::Begin {
                metadata,
                mounts,
                model,
            } => {
                self.encoder.begin(mounts, model.map(|m| *m));
                let record = mcap::records::Metadata {
                    name: "dsh".into(),
                    metadata,
                };
                if self.sink.mcap.write_metadata(&record).is_err() {
                    self.sink.failed();
                }
            }
            Item::Sample(mut sample) => {
                if let Some(reading) = &mut sample.reading
                    && let Some(shot) = reading.laser_shot.take()
                {
                    reading.laser = Some(shot.scan().ranges);
                }
                self.encoder.sample(*sample, &mut self.sink);
            }
        }
    }
}

impl Sink {
    /// Writes `data` as the message at `t` of the profile's channel `i`.
    pub(crate) fn emit(&mut self, t: f64, i: usize, data: &[u8]) {
        let ns = nanos(t);
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[i],
            sequence: self.sequence[i],
            log_time: ns,
            publish_time: ns,
        };
        self.sequence[i] = self.sequence[i].wrapping_add(1);
        match self.mcap.write_to_known_channel(&header, data) {
            Ok(()) => self.stats.written[i].fetch_add(1, Ordering::Relaxed),
            Err(_) => self.stats.errors.fetch_add(1, Ordering::Relaxed),
        };
    }

    /// A message that could not be encoded or written.
    pub(crate) fn failed(&self) {
        self.stats.errors.fetch_add(1, Ordering::Relaxed);
    }
}
