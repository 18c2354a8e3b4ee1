//! The simulator's map as a ROS occupancy grid: walls, boxes and laser points drawn into
//! cells. Pure: no I/O, tested alone. `dsh serve --ros2` latches it on `map`, and a ROS 2
//! recording writes it once.
use dsh_sim::{Map, Vec2};

use crate::{Header, MapMetaData, OccupancyGrid, Pose, Time};

/// Metres per cell unless the map is so large that the grid would pass [`MAX_CELLS`].
pub const RESOLUTION: f64 = 0.05;
/// Free cells kept around the map's bounds, so its outer walls are drawn inside the grid.
const MARGIN: f64 = 0.5;
/// Cells at most (64 MiB of `int8`); a larger map is drawn with coarser cells.
pub const MAX_CELLS: f64 = 64.0 * 1024.0 * 1024.0;

const OCCUPIED: i8 = 100;
const FREE: i8 = 0;

/// The occupancy grid of `map` in frame `map`: free inside its bounds, occupied where a wall,
/// a box side or a point lies. An empty map gives one free cell at the origin.
pub fn occupancy(map: &Map, stamp: Time) -> OccupancyGrid {
    let lines: Vec<_> = map.lines.iter().map(|s| (s.a, s.b)).collect();
    occupancy_of(&lines, &map.boxes(), &map.points, stamp)
}

/// The occupancy grid of a map given as its wall segments, its boxes' corners and its points
/// (what a recording keeps of the world's map), as [`occupancy`] draws it.
pub fn occupancy_of(
    lines: &[(Vec2, Vec2)],
    boxes: &[[Vec2; 4]],
    points: &[Vec2],
    stamp: Time,
) -> OccupancyGrid {
    let corners = lines
        .iter()
        .flat_map(|&(a, b)| [a, b])
        .chain(boxes.iter().flatten().copied())
        .chain(points.iter().copied());
    let (lo, hi) = bounds(corners).unwrap_or((Vec2 { x: 0.0, y: 0.0 }, Vec2 { x: 0.0, y: 0.0 }));
    let (w_m, h_m) = (hi.x - lo.x + 2.0 * MARGIN, hi.y - lo.y + 2.0 * MARGIN);
    // Drawn at the float32 the message carries, so a reader finds the cells where we put them.
    #[allow(clippy::cast_possible_truncation)]
    let resolution = f64::from(RESOLUTION.max((w_m * h_m / MAX_CELLS).sqrt()) as f32);
    let mut raster = Raster::new(
        Vec2 {
            x: lo.x - MARGIN,
            y: lo.y - MARGIN,
        },
        w_m,
        h_m,
        resolution,
    );
    for &(a, b) in lines {
        raster.segment(a, b);
    }
    for q in boxes {
        for k in 0..4 {
            raster.segment(q[k], q[(k + 1) % 4]);
        }
    }
    for p in points {
        raster.mark(*p);
    }
    OccupancyGrid {
        header: Header::new(stamp, "map"),
        info: MapMetaData {
            map_load_time: stamp,
            #[allow(clippy::cast_possible_truncation)]
            resolution: resolution as f32,
            width: raster.width,
            height: raster.height,
            origin: Pose::planar(raster.origin.x, raster.origin.y, 0.0),
        },
        data: raster.cells,
    }
}

/// The smallest box around `points` (low and high corners); None when there are none.
fn bounds(points: impl Iterator<Item = Vec2>) -> Option<(Vec2, Vec2)> {
    points.fold(None, |b, p| {
        let (lo, hi) = b.unwrap_or((p, p));
        Some((
            Vec2 {
                x: lo.x.min(p.x),
                y: lo.y.min(p.y),
            },
            Vec2 {
                x: hi.x.max(p.x),
                y: hi.y.max(p.y),
            },
        ))
    })
}

struct Raster {
    origin: Vec2,
    resolution: f64,
    width: u32,
    height: u32,
    cells: Vec<i8>,
}

impl Raster {
    fn new(origin: Vec2, w_m: f64, h_m: f64, resolution: f64) -> Self {
        // Both are at least 1 and at most MAX_CELLS (the resolution was chosen for that).
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let cells = |m: f64| ((m / resolution).ceil() as u32).max(1);
        let (width, height) = (cells(w_m), cells(h_m));
        Self {
            origin,
            resolution,
            width,
            height,
            cells: vec![FREE; width as usize * height as usize],
        }
    }

    fn mark(&mut self, p: Vec2) {
        let (cx, cy) = (
            ((p.x - self.origin.x) / self.resolution).floor(),
            ((p.y - self.origin.y) / self.resolution).floor(),
        );
        if cx >= 0.0 && cy >= 0.0 && cx < f64::from(self.width) && cy < f64::from(self.height) {
            // In range: checked just above.
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let i = cy as usize * self.width as usize + cx as usize;
            self.cells[i] = OCCUPIED;
        }
    }

    /// Every cell the segment passes through: sampled at a third of a cell, which cannot skip
    /// a cell the segment crosses by more than that.
    fn segment(&mut self, a: Vec2, b: Vec2) {
        let length = ((b.x - a.x).powi(2) + (b.y - a.y).powi(2)).sqrt();
        let steps = (length / (self.resolution / 3.0)).ceil().min(1e7);
        // A small non-negative whole number (capped just above).
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = steps as u64;
        for k in 0..=n {
            let t = if n == 0 { 0.0 } else { k as f64 / n as f64 };
            self.mark(Vec2 {
                x: a.x + t * (b.x - a.x),
                y: a.y + t * (b.y - a.y),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dsh_sim::parse_map;

    fn cell(grid: &OccupancyGrid, x: f64, y: f64) -> i8 {
        let o = grid.info.origin.position;
        let r = f64::from(grid.info.resolution);
        let (cx, cy) = (((x - o.x) / r) as usize, ((y - o.y) / r) as usize);
        grid.data[cy * grid.info.width as usize + cx]
    }

    #[test]
    fn walls_are_occupied_and_rooms_free() {
        // A 4 m square room in millimetres, as ARIA maps are.
        let map = parse_map(
            "2D-Map\nLINES\n0 0 4000 0\n4000 0 4000 4000\n4000 4000 0 4000\n0 4000 0 0\nDATA\n",
        )
        .unwrap();
        let grid = occupancy(&map, Time::default());
        assert_eq!(grid.header.frame_id, "map");
        assert_eq!(grid.info.width, 100, "4 m and two 0.5 m margins at 5 cm");
        assert_eq!(grid.data.len(), 100 * 100);
        assert_eq!(cell(&grid, 2.0, 0.0), 100);
        assert_eq!(cell(&grid, 4.0, 2.0), 100);
        assert_eq!(cell(&grid, 2.0, 2.0), 0);
        assert_eq!(cell(&grid, -0.3, 2.0), 0);
        let occupied = grid.data.iter().filter(|&&c| c == 100).count();
        assert!(
            (4 * 80..4 * 84).contains(&occupied),
            "{occupied} cells on the walls"
        );
    }

    #[test]
    fn the_office_fits_and_an_empty_map_is_one_cell() {
        let office = dsh_sim::World::office(dsh_sim::WorldConfig::default());
        let grid = occupancy(office.map(), Time::default());
        assert!(grid.data.contains(&100));
        assert!((grid.data.len() as f64) <= MAX_CELLS);
        let empty = occupancy(&Map::default(), Time::default());
        assert_eq!(
            empty.data.len() as u32,
            empty.info.width * empty.info.height
        );
        assert!(empty.data.iter().all(|&c| c == 0));
    }
}
