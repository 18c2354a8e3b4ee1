//! Where a [`Tracker`](super::Tracker)'s readings come from: the odometry, and the laser scan
//! or the sonar readings its model weighs by. A simulated world is read directly
//! ([`WorldSensors`] with the world locked by the caller, [`SimSensors`] locking a shared
//! one); a robot behind an otos server through its client ([`super::OtosSensors`]).

use std::sync::Arc;

use dsh_sim::{LaserScan, Pose, RobotId, SonarCursor, SonarReading, World};

use crate::config::SensorModel;
use crate::filter::Mcl;
use dsh_sim::SimWorld;

/// What one read gives the tracker.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    /// When `odometry` was measured (s, the source's clock: the world's, the robot link's).
    pub time: f64,
    pub odometry: Pose,
    /// A scan taken at `odometry`; only when the filter is due an update.
    pub scan: Option<LaserScan>,
    /// The sonar readings heard since the last read, each with the time its disc fired.
    pub fresh: Vec<SonarReading>,
}

/// A robot's sensors as a [`Tracker`](super::Tracker) reads them.
pub trait Sensors: Send {
    /// The odometry now and what `mcl`'s model weighs by: a laser scan when `mcl` is due an
    /// update (a simulated scan costs ray casting), the sonar readings heard since the last
    /// read. `None` while there is no odometry yet; an error when the sensors are gone.
    fn read(&mut self, mcl: &Mcl) -> Result<Option<Reading>, String>;

    /// `who` (the localize schema) woke and weighs by `model`: a source over the network
    /// has the streams sent from now on. Reading a simulated world costs nothing asleep.
    fn attend(&mut self, _who: &str, _model: SensorModel) -> Result<(), String> {
        Ok(())
    }

    /// `who` went to sleep: the streams it attended to may stop.
    fn ignore(&mut self, _who: &str) -> Result<(), String> {
        Ok(())
    }
}

impl<S: Sensors + ?Sized> Sensors for Box<S> {
    fn read(&mut self, mcl: &Mcl) -> Result<Option<Reading>, String> {
        (**self).read(mcl)
    }

    fn attend(&mut self, who: &str, model: SensorModel) -> Result<(), String> {
        (**self).attend(who, model)
    }

    fn ignore(&mut self, who: &str) -> Result<(), String> {
        (**self).ignore(who)
    }
}

/// Robot `robot` of a simulated world, read from the world the caller holds.
#[derive(Clone, Debug)]
pub struct WorldSensors {
    robot: RobotId,
    cursor: SonarCursor,
}

impl WorldSensors {
    pub fn new(robot: RobotId) -> WorldSensors {
        WorldSensors {
            robot,
            cursor: SonarCursor::default(),
        }
    }

    /// Reads the robot's odometry, and the sensor the model uses if an update is due.
    pub fn read(&mut self, world: &World, mcl: &Mcl) -> Result<Reading, String> {
        let r = world.robot(self.robot).map_err(|e| e.to_string())?;
        let odometry = r.odometry();
        let (scan, fresh) = match mcl.model() {
            SensorModel::Laser if mcl.due(odometry) => {
                let scanner = mcl.config().laser.scanner;
                let scan = world
                    .laser_scan(self.robot, &scanner)
                    .map_err(|e| e.to_string())?;
                (Some(scan), vec![])
            }
            SensorModel::Laser => (None, vec![]),
            SensorModel::Sonar => (None, r.fresh_sonar(&mut self.cursor)),
        };
        Ok(Reading {
            time: world.time(),
            odometry,
            scan,
            fresh,
        })
    }
}

/// Robot `robot` of a simulated world shared with its other users, locked for each read.
pub struct SimSensors {
    sim: Arc<dyn SimWorld>,
    world: WorldSensors,
}

impl SimSensors {
    pub fn new(sim: Arc<dyn SimWorld>, robot: RobotId) -> SimSensors {
        SimSensors {
            sim,
            world: WorldSensors::new(robot),
        }
    }
}

impl Sensors for SimSensors {
    fn read(&mut self, mcl: &Mcl) -> Result<Option<Reading>, String> {
        let mut reading = Err("the world is gone".to_owned());
        let sensors = &mut self.world;
        self.sim.with_world(&mut |w| reading = sensors.read(w, mcl));
        reading.map(Some)
    }
}
