//! QoS as ROS 2 uses them (rmw's profiles), one function per kind of topic, so that both of
//! our sides and every peer agree.
use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, WhenFull};

/// rmw's `sensor_data`: best effort, keep the last 5. A reader of this QoS also matches a
/// reliable writer, so a robot's scans reach us whichever it sends.
pub fn sensor_data() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_best_effort()
        .history(History::KeepLast { depth: 5 })
}

/// rmw's default profile: reliable, volatile, keep the last 10 (`cmd_vel`, `odom`, `tf`,
/// `dsh/*`). A reliable writer never blocks the caller for long: a full window fails at once
/// rather than stall the simulator or a schema.
pub fn default() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_reliable(WhenFull::Fail)
        .history(History::KeepLast { depth: 10 })
}

/// A latched topic (`map`, `tf_static`): reliable, transient local, keep the last one, so a
/// reader that joins later gets the last message at once.
pub fn latched() -> QosProfile {
    default()
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// `/clock` as rclcpp's `ClockQoS`: best effort, keep the last one.
pub fn clock() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_best_effort()
        .history(History::KeepLast { depth: 1 })
}
