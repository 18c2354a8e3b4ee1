//! The built-in world: a 20 x 12 m office (corridor, seven rooms with doors, furniture boxes, a
//! home and named goals), written here so the product runs without map files.

use crate::geometry::{Pose, Segment, Vec2};
use crate::map::{BOX_OBSTACLE, Map, MapObject};

/// Wall segments as (x1, y1, x2, y2) in metres.
const WALLS: &[(f64, f64, f64, f64)] = &[
    // Outer shell.
    (0.0, 0.0, 20.0, 0.0),
    (20.0, 0.0, 20.0, 12.0),
    (20.0, 12.0, 0.0, 12.0),
    (0.0, 12.0, 0.0, 0.0),
    // Corridor south wall (y = 5) with doors at x 2-3, 7-8, 12-13, 17-18.
    (0.0, 5.0, 2.0, 5.0),
    (3.0, 5.0, 7.0, 5.0),
    (8.0, 5.0, 12.0, 5.0),
    (13.0, 5.0, 17.0, 5.0),
    (18.0, 5.0, 20.0, 5.0),
    // Corridor north wall (y = 7) with doors at x 4-5, 9-10, 18-19.
    (0.0, 7.0, 4.0, 7.0),
    (5.0, 7.0, 9.0, 7.0),
    (10.0, 7.0, 18.0, 7.0),
    (19.0, 7.0, 20.0, 7.0),
    // Partitions between the south rooms.
    (5.0, 0.0, 5.0, 5.0),
    (10.0, 0.0, 10.0, 5.0),
    (15.0, 0.0, 15.0, 5.0),
    // Partitions between the north rooms.
    (6.0, 7.0, 6.0, 12.0),
    (13.0, 7.0, 13.0, 12.0),
    // A slanted screen in the south-east room.
    (16.0, 3.0, 17.8, 1.6),
    // A half wall splitting the lab's west side.
    (6.0, 9.5, 7.5, 9.5),
];

/// Solid boxes as opposite corners (x1, y1, x2, y2) in metres.
const BOXES: &[(f64, f64, f64, f64)] = &[
    // Lab table, between the lab door and the "Lab bench" goal.
    (8.0, 9.0, 11.0, 10.0),
    // Cabinet in the middle south room.
    (11.0, 1.0, 12.0, 2.5),
    // Pillar in the corridor.
    (15.8, 5.8, 16.2, 6.2),
    // Crate in the corridor, leaving a gap on its north side.
    (11.0, 5.0, 11.6, 5.9),
    // Desk in the north-east office.
    (15.0, 9.0, 16.0, 11.0),
    // Shelf in the west room.
    (0.0, 3.5, 1.2, 4.0),
];

/// Named places: (type, x, y, heading in degrees, label).
const PLACES: &[(&str, f64, f64, f64, &str)] = &[
    ("RobotHome", 1.5, 6.0, 0.0, "Home"),
    ("Goal", 2.5, 2.0, 0.0, "Kitchen"),
    ("Goal", 9.5, 11.0, 0.0, "Lab bench"),
    ("GoalWithHeading", 18.0, 10.5, 90.0, "Far office"),
    ("Goal", 18.5, 1.0, 0.0, "Printer"),
    ("Dock", 1.0, 11.0, 180.0, "Dock"),
];

/// The built-in office map. The "Lab bench" goal is behind a wall and a table when seen from
/// home, so reaching it needs a detour through the corridor and around the table.
pub fn office() -> Map {
    let lines = WALLS
        .iter()
        .map(|&(x1, y1, x2, y2)| Segment::new(Vec2::new(x1, y1), Vec2::new(x2, y2)))
        .collect();
    let mut objects: Vec<MapObject> = PLACES
        .iter()
        .map(|&(kind, x, y, deg, label)| MapObject {
            kind: kind.into(),
            pose: Pose::new(x, y, deg.to_radians()),
            name: String::new(),
            label: label.into(),
            params: Vec::new(),
        })
        .collect();
    objects.extend(BOXES.iter().map(|&(x1, y1, x2, y2)| MapObject {
        kind: BOX_OBSTACLE.into(),
        pose: Pose::default(),
        name: String::new(),
        label: String::new(),
        params: vec![x1, y1, x2, y2],
    }));
    Map {
        lines,
        points: Vec::new(),
        resolution: 0.0,
        objects,
        solid_kinds: Vec::new(),
    }
}
