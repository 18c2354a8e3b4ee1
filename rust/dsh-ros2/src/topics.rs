//! Typed publishers and subscriptions of our message types, named as ROS 2 names them.
use dsh_ros2_msgs::Message;
use ros2_client::dds::{Publisher, Subscription};
use ros2_client::{MessageTypeName, Name, Node, QosProfile};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::{Error, Result, dds};

/// `namespace` ("/" or "/robot0") and a relative `topic` ("scan", "dsh/trace") as a ROS name:
/// DDS topic `rt/robot0/scan`.
fn name(namespace: &str, topic: &str) -> Result<Name> {
    Name::new(namespace, topic)
        .map_err(|e| Error::Config(format!("topic {namespace} {topic}: {e}")))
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
