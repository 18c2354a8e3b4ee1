//! Typed publishers and subscriptions of our message types, named as ROS 2 names them.
use dsh_ros2_msgs::Message;
use ros2_client::dds::{Publisher, Subscription};
use ros2_client::{MessageTypeName, Name, Node, QosProfile};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::{Error, Result, dds};

/// `namespace` ("/" or "/robot0") and a relative `topic` ("scan", "camera/image_raw") as an
/// absolute ROS name: DDS topic `rt/robot0/camera/image_raw`.
fn name(namespace: &str, topic: &str) -> Result<Name> {
    let full = format!("{}/{topic}", namespace.trim_end_matches('/'));
    Name::parse(&full).map_err(|e| Error::Config(format!("topic {full}: {e}")))
}

fn topic<M: Message>(
    node: &Node,
    namespace: &str,
    topic: &str,
    qos: &QosProfile,
) -> Result<ros2_client::dds::rustdds::Topic> {
    node.create_topic(
        &name(namespace, topic)?,
        MessageTypeName::new(M::PACKAGE, M::NAME),
        qos,
    )
    .map_err(dds("cannot create a topic"))
}

pub fn publisher<M: Message + Serialize>(
    node: &mut Node,
    namespace: &str,
    name: &str,
    qos: QosProfile,
) -> Result<Publisher<M>> {
    let t = topic::<M>(node, namespace, name, &qos)?;
    node.create_publisher(&t, Some(qos))
        .map_err(dds("cannot create a publisher"))
}

pub fn subscription<M: Message + DeserializeOwned + 'static>(
    node: &mut Node,
    namespace: &str,
    name: &str,
    qos: QosProfile,
) -> Result<Subscription<M>> {
    let t = topic::<M>(node, namespace, name, &qos)?;
    node.create_subscription(&t, Some(qos))
        .map_err(dds("cannot create a subscription"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_join_the_namespace_and_may_have_slashes() {
        let node = ros2_client::NodeName::new("/elsewhere", "n").unwrap();
        let dds = |ns, t| name(ns, t).unwrap().to_dds_name("rt", &node, "");
        assert_eq!(dds("/", "scan"), "rt/scan");
        assert_eq!(dds("/robot0", "scan"), "rt/robot0/scan");
        assert_eq!(
            dds("/robot0/", "camera/image_raw"),
            "rt/robot0/camera/image_raw"
        );
        assert_eq!(dds("/", "dsh/trace"), "rt/dsh/trace");
        assert!(name("/", "bad name").is_err());
        assert!(name("/robot-0", "scan").is_err());
    }
}
