//! A CDR payload of any of our types, by its type name, as JSON: for readers that learn the
//! type from a recording (`dsh replay` of a ROS 2 bag) rather than from their code. Fields
//! are named as in the definitions; a float that is not finite (`inf`: no return) is `null`,
//! byte arrays are arrays of numbers.
use crate::cdr::{CdrError, decode};
use crate::{
    Clock, CompressedImage, Duration, Image, LaserScan, MapMetaData, OccupancyGrid, Odometry,
    Point, Pose, PoseArray, PoseWithCovariance, Quaternion, Range, StringMsg, TfMessage, Time,
    Transform, TransformStamped, Twist, TwistStamped, TwistWithCovariance, Vector3,
};
use crate::{Header, Message};

fn json<M: serde::de::DeserializeOwned + serde::Serialize>(
    payload: &[u8],
) -> Result<String, CdrError> {
    let m: M = decode(payload)?;
    serde_json::to_string(&m).map_err(|e| CdrError(e.to_string()))
}

macro_rules! by_name {
    ($type_name:expr, $payload:expr, $($ty:ty),* $(,)?) => {{
        let name = $type_name.replacen("/msg/", "/", 1);
        $(if name == format!("{}/{}", <$ty as Message>::PACKAGE, <$ty as Message>::NAME) {
            return json::<$ty>($payload);
        })*
        Err(CdrError(format!("{} is not a type dsh knows", $type_name)))
    }};
}

/// The message of `payload` (CDR, header included) of type `type_name`
/// (`sensor_msgs/msg/LaserScan` or `sensor_msgs/LaserScan`) as a JSON object.
pub fn to_json(type_name: &str, payload: &[u8]) -> Result<String, CdrError> {
    by_name!(
        type_name,
        payload,
        Time,
        Duration,
        Clock,
        Header,
        StringMsg,
        Vector3,
        Point,
        Quaternion,
        Pose,
        PoseArray,
        PoseWithCovariance,
        Twist,
        TwistStamped,
        TwistWithCovariance,
        Transform,
        TransformStamped,
        MapMetaData,
        OccupancyGrid,
        Odometry,
        CompressedImage,
        Image,
        LaserScan,
        Range,
        TfMessage,
    )
}
