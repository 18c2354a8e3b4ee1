//! The running robot server: the otos listener and the Pioneer link, started and stopped
//! together.
use std::io;
use std::net::SocketAddr;
use std::sync::Arc;

use dsh_net::server::{Server, ServerOptions, ServerStats};

use crate::config::RobotServerConfig;
use crate::motors::Motors;
use crate::pioneer::{LinkStats, PioneerLink};
use crate::service::Otos;

/// A running otos server. Dropping it stops it.
pub struct RobotServer {
    server: Server,
    link: PioneerLink,
}

impl RobotServer {
    /// Connects to the robot, then listens. Fails if the robot does not answer within
    /// `config.connect_timeout` or the address cannot be bound; later link drops are retried.
    pub fn start(config: RobotServerConfig) -> io::Result<RobotServer> {
        dsh_base::log::set_verbose(config.verbose);
        let otos = Otos::new(Motors::new(config.watchdog));
        let mut options = ServerOptions::new(config.bind, "otos");
        options.outbox_capacity = config.outbox_capacity;
        let link = PioneerLink::start(config, Arc::clone(&otos))?;
        let server = Server::start(options, otos)?;
        Ok(RobotServer { server, link })
    }

    /// Where clients connect.
    pub fn address(&self) -> SocketAddr {
        self.server.address()
    }

    /// The client-side counters.
    pub fn stats(&self) -> ServerStats {
        self.server.stats()
    }

    /// The robot-side counters.
    pub fn link_stats(&self) -> LinkStats {
        self.link.stats()
    }

    /// Disconnects every client, stops the robot and closes the link. Idempotent.
    pub fn stop(&mut self) {
        self.server.stop();
        self.link.stop();
    }
}
