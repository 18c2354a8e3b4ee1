//! The ROS 2 interface definitions of our messages, and their full `ros2msg` text as rosbag2
//! writes it into a bag's schemas.
//!
//! The `.msg` files under `msg/` are the Jazzy interfaces as they are installed
//! (`common_interfaces`, `rcl_interfaces`' `builtin_interfaces` and `rosgraph_msgs`,
//! `geometry2`'s `tf2_msgs`), copied unchanged, comments and all. The full text of a type is
//! its definition followed by each type it depends on, depth first, each once, after a line
//! of 80 `=` and `MSG: package/Type`: what rosbag2's `LocalMessageDefinitionSource` writes
//! (its dependencies in name order, as its `std::set` keeps them), so a reader that decodes
//! by the bag's own definitions (rosbags, Foxglove, the `mcap` tools) knows every field.
use std::collections::BTreeSet;

macro_rules! definitions {
    ($($package:literal / $name:literal),* $(,)?) => {
        /// Every definition: (`package/Type`, its `.msg` text).
        const DEFINITIONS: &[(&str, &str)] = &[
            $((concat!($package, "/", $name),
               include_str!(concat!("../msg/", $package, "/", $name, ".msg")))),*
        ];
    };
}

definitions! {
    "builtin_interfaces" / "Time",
    "builtin_interfaces" / "Duration",
    "rosgraph_msgs" / "Clock",
    "std_msgs" / "Header",
    "std_msgs" / "String",
    "geometry_msgs" / "Vector3",
    "geometry_msgs" / "Point",
    "geometry_msgs" / "Quaternion",
    "geometry_msgs" / "Pose",
    "geometry_msgs" / "PoseArray",
    "geometry_msgs" / "PoseWithCovariance",
    "geometry_msgs" / "Twist",
    "geometry_msgs" / "TwistStamped",
    "geometry_msgs" / "TwistWithCovariance",
    "geometry_msgs" / "Transform",
    "geometry_msgs" / "TransformStamped",
    "nav_msgs" / "MapMetaData",
    "nav_msgs" / "OccupancyGrid",
    "nav_msgs" / "Odometry",
    "sensor_msgs" / "CompressedImage",
    "sensor_msgs" / "Image",
    "sensor_msgs" / "LaserScan",
    "sensor_msgs" / "Range",
    "tf2_msgs" / "TFMessage",
}

/// The built-in field types, which have no definition of their own.
const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
];

/// `package/Type` of `package/msg/Type` or `package/Type`.
fn short(type_name: &str) -> String {
    type_name.replacen("/msg/", "/", 1)
}

/// The `.msg` text of `package/Type` (or `package/msg/Type`), when it is one of ours.
pub fn msg(type_name: &str) -> Option<&'static str> {
    let name = short(type_name);
    DEFINITIONS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// The message types a definition's fields use, as `package/Type` (a bare `Type` is of the
/// definition's own package), in name order: the first word of each field line, without its
/// array brackets, when it is not a built-in type. Constants (`uint8 INFRARED=1`) are of
/// built-in types.
fn dependencies(text: &str, package: &str) -> BTreeSet<String> {
    text.lines()
        .filter_map(|line| {
            let line = line.trim_start();
            // A field line has its type, then whitespace (the name follows).
            let (word, _) = line.split_once(char::is_whitespace)?;
            let ty = word.split('[').next().unwrap_or(word);
            let ty = ty.split("<=").next().unwrap_or(ty);
            let valid = !ty.is_empty()
                && ty
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/');
            (valid && !PRIMITIVES.contains(&ty)).then(|| {
                if ty.contains('/') {
                    ty.to_string()
                } else {
                    format!("{package}/{ty}")
                }
            })
        })
        .collect()
}

/// The full `ros2msg` text of `type_name` (`sensor_msgs/msg/LaserScan`): its definition, then
/// every type it depends on, as rosbag2 writes it. None when it, or a type it uses, is not
/// one of ours.
pub fn full_text(type_name: &str) -> Option<String> {
    fn append(name: &str, seen: &mut BTreeSet<String>, out: &mut String) -> Option<()> {
        let text = msg(name)?;
        out.push_str(text);
        let package = name.split('/').next().unwrap_or_default();
        for dep in dependencies(text, package) {
            if seen.insert(dep.clone()) {
                out.push('\n');
                out.push_str(&"=".repeat(80));
                out.push_str("\nMSG: ");
                out.push_str(&dep);
                out.push('\n');
                append(&dep, seen, out)?;
            }
        }
        Some(())
    }
    let mut out = String::new();
    append(&short(type_name), &mut BTreeSet::new(), &mut out)?;
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scan_brings_its_header_and_the_header_its_time() {
        let text = full_text("sensor_msgs/msg/LaserScan").unwrap();
        let bar = "=".repeat(80);
        assert!(text.starts_with(msg("sensor_msgs/LaserScan").unwrap()));
        let parts: Vec<&str> = text.split(&format!("\n{bar}\n")).collect();
        assert_eq!(parts.len(), 3);
        assert!(parts[1].starts_with("MSG: std_msgs/Header\n"));
        assert!(parts[2].starts_with("MSG: builtin_interfaces/Time\n"));
        assert!(parts[0].contains("float32[] ranges"));
    }

    #[test]
    fn dependencies_are_each_once_in_name_order_depth_first() {
        let text = full_text("nav_msgs/msg/Odometry").unwrap();
        let deps: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("MSG: "))
            .collect();
        assert_eq!(
            deps,
            [
                "geometry_msgs/PoseWithCovariance",
                "geometry_msgs/Pose",
                "geometry_msgs/Point",
                "geometry_msgs/Quaternion",
                "geometry_msgs/TwistWithCovariance",
                "geometry_msgs/Twist",
                "geometry_msgs/Vector3",
                "std_msgs/Header",
                "builtin_interfaces/Time",
            ]
        );
    }

    #[test]
    fn constants_and_comments_are_no_dependencies() {
        let deps = dependencies(msg("sensor_msgs/Range").unwrap(), "sensor_msgs");
        assert_eq!(deps.into_iter().collect::<Vec<_>>(), ["std_msgs/Header"]);
        assert!(full_text("geometry_msgs/msg/Nothing").is_none());
    }
}
