//! The static world as the sensors and the collision test see it: map lines, solid boxes and
//! (optionally) DATA points. The sensors see segments (a box by its four sides), each with a
//! camera colour, in a uniform grid; the robots collide with parry2d solids (walls as segments,
//! boxes as cuboids) in parry2d's BVH.

use parry2d::partitioning::{Bvh, BvhBuildStrategy};

use crate::geometry::{Aabb, Segment, Vec2};
use crate::grid::{Grid, segment_meets_box};
use crate::map::Map;
use crate::shapes::{Solid, parry_aabb};

/// The colour boxes have in the camera image unless given one (`World::add_coloured_box`).
pub(crate) const BOX_COLOUR: [u8; 3] = [40, 170, 60];
/// The colour DATA points have in the camera image.
const POINT_COLOUR: [u8; 3] = [150, 150, 150];

/// A ray's hit on a segment: the segment's index and the distance along the ray.
pub(crate) type SegmentHit = (usize, f64);

/// Static obstacles ready for ray casts and overlap tests.
#[derive(Clone, Debug)]
pub(crate) struct Scene {
    pub(crate) segments: Vec<Segment>,
    pub(crate) colours: Vec<[u8; 3]>,
    /// Whether each segment is a side of a solid box (drawn lower than walls by the camera).
    pub(crate) is_box: Vec<bool>,
    grid: Grid,
    /// What the robots collide with; leaf i of `bvh` is `solids[i]`.
    pub(crate) solids: Vec<Solid>,
    pub(crate) bvh: Bvh,
}

impl Scene {
    /// Builds the scene of `map`; with `include_points`, each DATA point becomes a small cross of
    /// the map's resolution (2 cm when none is given), as MobileSim treats points as obstacles.
    /// Box k of `map.boxes()` has colour `box_colours[k]`, `BOX_COLOUR` past its end.
    pub(crate) fn new(map: &Map, include_points: bool, box_colours: &[[u8; 3]]) -> Self {
        let mut segments = Vec::new();
        let mut colours = Vec::new();
        let mut is_box = Vec::new();
        let mut solids = Vec::new();
        for (i, s) in map.lines.iter().enumerate() {
            segments.push(*s);
            colours.push(wall_colour(i));
            is_box.push(false);
            solids.push(Solid::Wall(*s));
        }
        for (b, quad) in map.boxes().iter().enumerate() {
            solids.push(Solid::from_quad(quad));
            let colour = box_colours.get(b).copied().unwrap_or(BOX_COLOUR);
            for k in 0..4 {
                segments.push(Segment::new(quad[k], quad[(k + 1) % 4]));
                colours.push(colour);
                is_box.push(true);
            }
        }
        if include_points {
            let h = if map.resolution > 0.0 {
                map.resolution / 2.0
            } else {
                0.01
            };
            for p in &map.points {
                for d in [Vec2::new(h, h), Vec2::new(h, -h)] {
                    segments.push(Segment::new(*p - d, *p + d));
                    solids.push(Solid::Wall(Segment::new(*p - d, *p + d)));
                    colours.push(POINT_COLOUR);
                    is_box.push(false);
                }
            }
        }
        let boxes: Vec<Aabb> = segments.iter().map(Segment::aabb).collect();
        let cell = cell_size(&boxes);
        let grid = Grid::build(&boxes, cell, |i, c| {
            segment_meets_box(segments[i].a, segments[i].b, c)
        });
        let leaves: Vec<_> = solids.iter().map(|s| parry_aabb(&s.aabb())).collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves);
        Self {
            segments,
            colours,
            is_box,
            grid,
            solids,
            bvh,
        }
    }

    /// The nearest segment hit by the unit ray within `max_t`: `(segment index, distance)`.
    pub(crate) fn cast(&self, origin: Vec2, dir: Vec2, max_t: f64) -> Option<SegmentHit> {
        self.grid.cast(origin, dir, max_t, |i| {
            self.segments[i].ray_hit(origin, dir)
        })
    }

    /// One walk along the ray giving the nearest wall (anything but a box side) and the nearest
    /// box side before it, for the camera, which draws boxes lower than walls.
    pub(crate) fn cast_wall_and_box(
        &self,
        origin: Vec2,
        dir: Vec2,
        max_t: f64,
    ) -> (Option<SegmentHit>, Option<SegmentHit>) {
        let mut nearest_box: Option<SegmentHit> = None;
        // Box hits are recorded, not returned, so the walk goes on to the wall behind them.
        let wall = self.grid.cast(origin, dir, max_t, |i| {
            let t = self.segments[i].ray_hit(origin, dir)?;
            if !self.is_box[i] {
                return Some(t);
            }
            if t <= max_t && nearest_box.is_none_or(|(_, b)| t < b) {
                nearest_box = Some((i, t));
            }
            None
        });
        let limit = wall.map_or(max_t, |(_, t)| t);
        (wall, nearest_box.filter(|(_, t)| *t < limit))
    }

    /// Switches between the grid and a loop over every segment (the benchmark baseline).
    pub(crate) fn set_brute_force(&mut self, on: bool) {
        self.grid.set_brute_force(on);
    }
}

/// A cell size giving a few segments per cell: about the mean spacing of segments over the
/// covered area, kept between 0.25 m and 4 m.
fn cell_size(boxes: &[Aabb]) -> f64 {
    let mut b = Aabb::empty();
    boxes.iter().for_each(|x| b.union(x));
    if !b.is_valid() || boxes.is_empty() {
        return 1.0;
    }
    let area = ((b.max.x - b.min.x) * (b.max.y - b.min.y)).max(1.0);
    (0.5 * (area / boxes.len() as f64).sqrt()).clamp(0.25, 4.0)
}

/// A distinct, fairly saturated colour per wall, so the camera shows wall boundaries.
fn wall_colour(i: usize) -> [u8; 3] {
    const PALETTE: [[u8; 3]; 8] = [
        [200, 180, 150],
        [170, 190, 210],
        [210, 200, 120],
        [190, 150, 150],
        [150, 190, 160],
        [180, 160, 200],
        [220, 170, 110],
        [140, 170, 190],
    ];
    PALETTE[i % PALETTE.len()]
}
