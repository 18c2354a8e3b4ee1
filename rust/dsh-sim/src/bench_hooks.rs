//! What `dsh-bench` needs from the simulator's private acceleration structures, and nothing
//! else: the benchmark measures the uniform grids of `Scene` and `Crowd` against parry2d's BVH
//! on the same rays, so it has to reach them. They are not API (they change whenever the ray
//! path does), hence `#[doc(hidden)]` rather than public types.

use crate::crowd::Crowd;
use crate::geometry::{Aabb, Pose, Segment, Vec2};
use crate::world::{RobotId, World};

/// The static segments the world's rays meet (map lines and the outlines of its boxes).
pub fn static_segments(world: &World) -> &[Segment] {
    &world.scene().segments
}

/// `b` as the padded parry2d box the world's BVHs use.
pub fn parry_aabb(b: &Aabb) -> parry2d::bounding_volume::Aabb {
    crate::shapes::parry_aabb(b)
}

/// True when `body` (robot frame, convex, bounding radius `radius`) at `pose` meets no solid
/// and no robot other than `exclude`.
pub fn is_free(
    world: &World,
    body: &[Vec2],
    radius: f64,
    pose: &Pose,
    exclude: Option<RobotId>,
) -> bool {
    world.is_free(&crate::shapes::body_polygon(body), radius, pose, exclude)
}

/// Casts against the robots only, through the crowd's grid or its BVH.
pub struct RobotRays<'a>(&'a Crowd);

/// The robots of `world` as ray targets.
pub fn robot_rays(world: &World) -> RobotRays<'_> {
    RobotRays(world.crowd())
}

impl RobotRays<'_> {
    /// The nearest robot other than `exclude` hit by the unit ray within `max_t`, through the
    /// grid: (robot index, distance).
    #[inline]
    pub fn cast(
        &self,
        o: Vec2,
        d: Vec2,
        max_t: f64,
        exclude: Option<usize>,
    ) -> Option<(usize, f64)> {
        self.0.cast(o, d, max_t, exclude)
    }

    /// The same cast through the crowd's parry2d BVH.
    #[inline]
    pub fn cast_bvh(
        &self,
        o: Vec2,
        d: Vec2,
        max_t: f64,
        exclude: Option<usize>,
    ) -> Option<(usize, f64)> {
        self.0.cast_bvh(o, d, max_t, exclude)
    }
}
