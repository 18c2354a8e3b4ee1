//! The DDS participant: which domain, which interfaces, read from the standard ROS 2
//! environment variables.
//!
//! ros2-client reads none of them (`Context::new()` is domain 0 on every interface), so this
//! module does. The participant stays on the loopback interface unless told otherwise, like
//! dsh's socket servers, which bind 127.0.0.1: RustDDS announces itself by multicast on every
//! multicast-capable interface by default, and `with_only_networks([127.0.0.1])` is what
//! keeps its announcements and advertised locators on `lo` (its unicast sockets still bind
//! the wildcard address, but nothing off loopback learns of them).
use std::net::Ipv4Addr;

use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::{Context, Node, NodeName, NodeOptions};

use crate::error::{Error, Result, dds};

/// How far discovery reaches: ROS 2's `ROS_AUTOMATIC_DISCOVERY_RANGE`, less `OFF`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Range {
    /// The loopback interface only (dsh's default, and ROS 2's `LOCALHOST`).
    #[default]
    Localhost,
    /// Every interface, so peers on the LAN see the participant (`SUBNET`).
    Subnet,
}

impl Range {
    /// `localhost` or `subnet`, any case (as the variable and `--ros2-range` spell them).
    pub fn parse(s: &str) -> Result<Self> {
        match s.to_ascii_uppercase().as_str() {
            "LOCALHOST" => Ok(Self::Localhost),
            "SUBNET" => Ok(Self::Subnet),
            _ => Err(Error::Config(format!(
                "discovery range {s:?}: expected localhost or subnet"
            ))),
        }
    }
}

/// Which domain and how far: what a participant is made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Ros2Config {
    pub domain: u16,
    pub range: Range,
}

/// The largest domain id ROS 2 allows (its port arithmetic runs out past it).
pub const MAX_DOMAIN_ID: u16 = 232;

impl Ros2Config {
    /// From the environment: `ROS_DOMAIN_ID` (0 when unset or empty),
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE` (`LOCALHOST`, `SUBNET`; unset, empty or
    /// `SYSTEM_DEFAULT` is dsh's default, loopback), and the older `ROS_LOCALHOST_ONLY=1`.
    pub fn from_env() -> Result<Self> {
        Self::from_vars(|name| std::env::var(name).ok())
    }

    /// As [`Ros2Config::from_env`], over any source of variables (tests).
    pub fn from_vars(var: impl Fn(&str) -> Option<String>) -> Result<Self> {
        let domain = match var("ROS_DOMAIN_ID").as_deref().map(str::trim) {
            None | Some("") => 0,
            Some(s) => s
                .parse::<u16>()
                .ok()
                .filter(|d| *d <= MAX_DOMAIN_ID)
                .ok_or_else(|| {
                    Error::Config(format!(
                        "ROS_DOMAIN_ID={s:?}: expected 0 to {MAX_DOMAIN_ID}"
                    ))
                })?,
        };
        let range = match var("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .as_deref()
            .map(str::trim)
        {
            None | Some("") => Range::default(),
            Some(s) if s.eq_ignore_ascii_case("SYSTEM_DEFAULT") => Range::default(),
            Some(s) if s.eq_ignore_ascii_case("OFF") => {
                return Err(Error::Config(
                    "ROS_AUTOMATIC_DISCOVERY_RANGE=OFF (no discovery at all) is not supported"
                        .into(),
                ));
            }
            Some(s) => Range::parse(s)?,
        };
        let localhost_only = var("ROS_LOCALHOST_ONLY").is_some_and(|v| v.trim() == "1");
        Ok(Self {
            domain,
            range: if localhost_only {
                Range::Localhost
            } else {
                range
            },
        })
    }

    /// A ROS 2 context (one DDS participant) in this domain, on these interfaces.
    pub fn context(&self) -> Result<Context> {
        let builder = DomainParticipantBuilder::new(self.domain);
        let builder = match self.range {
            Range::Localhost => builder.with_only_networks([Ipv4Addr::LOCALHOST]),
            Range::Subnet => builder,
        };
        let participant = builder
            .build()
            .map_err(dds("cannot create a participant"))?;
        Context::from_domain_participant(participant).map_err(dds("cannot create a context"))
    }
}

/// A node named `name` in `namespace` ("/" for the root), with no rosout and no parameter
/// services: dsh has nothing to say on them, and every topic is a discovery cost.
pub fn node(context: &Context, namespace: &str, name: &str) -> Result<Node> {
    let node_name = NodeName::new(namespace, name)
        .map_err(|e| Error::Config(format!("node {namespace}{name}: {e}")))?;
    let options = NodeOptions::new()
        .enable_rosout(false)
        .start_parameter_services(false);
    context
        .new_node(node_name, options)
        .map_err(dds("cannot create a node"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(vars: &[(&str, &str)]) -> Result<Ros2Config> {
        Ros2Config::from_vars(|name| {
            vars.iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| (*v).to_owned())
        })
    }

    #[test]
    fn loopback_and_domain_zero_by_default() {
        assert_eq!(config(&[]).unwrap(), Ros2Config::default());
        assert_eq!(config(&[]).unwrap().range, Range::Localhost);
        let system = config(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "SYSTEM_DEFAULT")]).unwrap();
        assert_eq!(system.range, Range::Localhost);
    }

    #[test]
    fn the_variables_are_honoured() {
        let c = config(&[
            ("ROS_DOMAIN_ID", "42"),
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET"),
        ])
        .unwrap();
        assert_eq!((c.domain, c.range), (42, Range::Subnet));
        let c = config(&[
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "subnet"),
            ("ROS_LOCALHOST_ONLY", "1"),
        ])
        .unwrap();
        assert_eq!(c.range, Range::Localhost, "ROS_LOCALHOST_ONLY=1 wins");
    }

    #[test]
    fn malformed_variables_are_errors() {
        for vars in [
            [("ROS_DOMAIN_ID", "233")],
            [("ROS_DOMAIN_ID", "-1")],
            [("ROS_DOMAIN_ID", "one")],
            [("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")],
            [("ROS_AUTOMATIC_DISCOVERY_RANGE", "lan")],
        ] {
            assert!(matches!(config(&vars), Err(Error::Config(_))), "{vars:?}");
        }
    }
}
