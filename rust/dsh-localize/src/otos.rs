//! A robot behind an otos robot server as a [`Tracker`]'s sensors: the readings the otos
//! client's reader thread keeps (`dsh_net::client`), read in place, so an update costs no
//! copy of the state and no interpreter. The map does not come over the network: the caller
//! gives it.

use std::sync::Arc;

use dsh_net::client::{
    Encoders, OTOS_LASER_START as LASER_START, OTOS_LASER_STEP as LASER_STEP, OtosClient,
    OtosState, otos_odometry,
};
use dsh_proto::jde::Stream;
use dsh_sim::{LaserScan, Map, Pose, RobotModel, SonarReading};

use crate::config::{LocalizeConfig, SensorModel, SonarCone};
use crate::filter::Mcl;
use crate::schema::{LocalizeError, Tracker};
use crate::sensors::{Reading, Sensors};

/// otos caps laser ranges at 8000 mm, which also means nothing seen (docs/servers.md).
const LASER_MAX_RANGE: f64 = 8.0;

/// Robot time (s) a laser model waits after waking for a first scan before it calls the
/// robot laserless: otos sends a scan after every SIP when there is one, and none at all from
/// a robot whose laser it does not read.
const NO_LASER_AFTER: f64 = 3.0;

/// The robot behind `client`, its odometry in the frame whose pose `origin` is the robot's
/// start (the map frame, as `NetworkRobot`'s `origin` puts it).
pub struct OtosSensors {
    client: Arc<OtosClient>,
    origin: Pose,
    /// Readings with a `seq` up to this have been used or passed over.
    seen: u64,
    /// The client's `seq` when the schema woke, and the robot time of its first read since.
    woke: (u64, Option<f64>),
}

impl OtosSensors {
    pub fn new(client: Arc<OtosClient>, origin: Pose) -> OtosSensors {
        OtosSensors {
            client,
            origin,
            seen: 0,
            woke: (0, None),
        }
    }

    /// A tracker of a robot of `model` on `map` read through these sensors. The sonar cone
    /// defaults to one ray, the cone of the simulator behind `dsh serve` and of MobileSim: a
    /// real Pioneer's Polaroid discs need [`SonarCone::PIONEER`] in `config`.
    pub fn tracker(
        self,
        map: &Map,
        include_points: bool,
        model: &RobotModel,
        mut config: LocalizeConfig,
    ) -> Result<Tracker<Box<dyn Sensors>>, LocalizeError> {
        config.laser.scanner.max_range = LASER_MAX_RANGE;
        config.sonar.cone.get_or_insert(SonarCone::RAY);
        let sensors: Box<dyn Sensors> = Box::new(self);
        Tracker::with_sensors(map, include_points, model, config, sensors)
    }

    fn pose(&self, encoders: Encoders) -> Pose {
        let (x, y, theta) = otos_odometry(encoders);
        self.origin.compose(&Pose::new(x, y, theta))
    }

    fn read_state(&mut self, s: &OtosState, mcl: &Mcl) -> Result<Option<Reading>, String> {
        if s.closed {
            return Err("the robot server (otos) closed the connection".into());
        }
        let Some(latest) = &s.encoders else {
            return Ok(None);
        };
        let now = seconds(latest.value);
        let woke_at = *self.woke.1.get_or_insert(now);
        let mut reading = Reading {
            time: now,
            odometry: self.pose(latest.value),
            scan: None,
            fresh: vec![],
        };
        match mcl.model() {
            SensorModel::Laser => {
                if s.laser.as_ref().is_none_or(|l| l.seq <= self.woke.0) {
                    if now - woke_at > NO_LASER_AFTER {
                        return Err(format!(
                            "no laser scan from the robot server in {NO_LASER_AFTER} s since \
                             Localize woke: the robot has no laser otos reads (it reads a \
                             simulator's, not a real Pioneer's SICK); localize it with \
                             model=\"sonar\""
                        ));
                    }
                    return Ok(Some(reading));
                }
                // A scan follows its SIP's encoders: it was taken at the last ones before it.
                let scan = s.laser.as_ref().filter(|l| l.seq > self.seen);
                let taken = scan.filter(|_| mcl.due(reading.odometry)).and_then(|l| {
                    let at = s.recent_encoders.iter().rev().find(|e| e.seq < l.seq)?;
                    Some((l, at))
                });
                if let Some((l, at)) = taken {
                    self.seen = l.seq;
                    reading.time = seconds(at.value);
                    reading.odometry = self.pose(at.value);
                    reading.scan = Some(LaserScan {
                        start_angle: LASER_START,
                        step_angle: LASER_STEP,
                        ranges: l.value.iter().map(|mm| f64::from(*mm) / 1000.0).collect(),
                        time: reading.time,
                    });
                }
            }
            SensorModel::Sonar => {
                // A SIP's sonar comes just before its encoders: each reading was heard at the
                // first encoders after it. Those whose encoders have not come yet wait.
                let oldest = s.recent_encoders.front().map_or(u64::MAX, |e| e.seq);
                for (disc, r) in &s.sonar {
                    if r.seq <= self.seen || r.seq >= latest.seq || r.seq < oldest {
                        continue;
                    }
                    if let Some(at) = s.recent_encoders.iter().find(|e| e.seq > r.seq) {
                        reading.fresh.push(SonarReading {
                            disc: *disc as usize,
                            range: r.value / 1000.0,
                            time: seconds(at.value),
                            seq: r.seq,
                        });
                    }
                }
                self.seen = latest.seq;
            }
        }
        Ok(Some(reading))
    }
}

fn seconds((_, _, _, time_us): Encoders) -> f64 {
    time_us as f64 / 1e6
}

fn streams(model: SensorModel) -> [Stream; 2] {
    match model {
        SensorModel::Laser => [Stream::Encoders, Stream::Laser],
        SensorModel::Sonar => [Stream::Encoders, Stream::Sonar],
    }
}

impl Sensors for OtosSensors {
    fn read(&mut self, mcl: &Mcl) -> Result<Option<Reading>, String> {
        let client = Arc::clone(&self.client);
        client.with_state(|s| self.read_state(s, mcl))
    }

    fn attend(&mut self, who: &str, model: SensorModel) -> Result<(), String> {
        // What came before waking is old: the streams may have stopped meanwhile.
        self.seen = self.client.with_state(|s| s.updates);
        self.woke = (self.seen, None);
        self.client
            .attend(who, &streams(model))
            .map_err(|e| format!("cannot subscribe to the robot server's streams: {e}"))
    }

    fn ignore(&mut self, who: &str) -> Result<(), String> {
        self.client
            .ignore(who)
            .map_err(|e| format!("cannot unsubscribe from the robot server's streams: {e}"))
    }
}
