"""A grid planner over a map: the internalized plan of the ``navigate`` schema.

The map's walls, boxes and points are rasterized into an occupancy grid, inflated by the
robot's clearance, and searched with weighted A* (8-connected); the path is pruned to the
waypoints that see each other. Obstacles met on the way can be added, and the route planned
again. The searches are Rust's (``dsh-schemas``' ``planner.rs``), over this class's grids.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import numpy.typing as npt

from dsh import _core
from dsh.errors import InvalidArgumentError


class GridPlanner:
    """Plans collision-free routes over a map's geometry (metres)."""

    def __init__(
        self,
        segments: npt.ArrayLike,
        points: npt.ArrayLike | None = None,
        *,
        resolution: float = 0.1,
        clearance: float = 0.3,
        margin: float = 1.0,
    ) -> None:
        seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
        pts = np.zeros((0, 2)) if points is None else np.asarray(points, np.float64).reshape(-1, 2)
        everything = np.vstack([seg[:, :2], seg[:, 2:], pts]) if len(seg) or len(pts) else None
        if everything is None or len(everything) == 0:
            raise InvalidArgumentError("a planner needs some map geometry (segments or points)")
        self.resolution = resolution
        self.clearance = clearance
        self.goals: dict[str, tuple[float, float]] = {}
        """The map's goals by name, (x, y) (``from_world``): navigate takes a goal by name."""
        self.origin = everything.min(axis=0) - margin
        size = np.ceil((everything.max(axis=0) + margin - self.origin) / resolution).astype(int) + 1
        self.shape = (int(size[1]), int(size[0]))  # rows = y, cols = x
        self.walls = np.zeros(self.shape, dtype=bool)
        # The map's geometry as points 5 cm apart, sorted by x (``walls_near`` reads them
        # exactly, where the grid would be off by up to half a cell), and what was added.
        outline = np.vstack((_sample_segments(seg, resolution / 2), pts))
        self._points = outline[np.argsort(outline[:, 0], kind="stable")]
        self._added = np.zeros((0, 2))
        # The same points, and the added ones, for ``walls_near`` and the known-walls schema
        # in Rust (``dsh-schemas``' ``walls.rs``).
        self.wall_points = _core.WallPoints(np.ascontiguousarray(self._points))
        self._mark(self._points)
        self._map_walls = self.walls.copy()
        self._inflate()

    def __getstate__(self) -> dict[str, object]:
        # The Rust copy of the points is made again from them (a copy, a pickle, a process).
        return {k: v for k, v in self.__dict__.items() if k != "wall_points"}

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self.wall_points = _core.WallPoints(np.ascontiguousarray(self._points))
        if len(self._added):
            self.wall_points.add(np.ascontiguousarray(self._added))

    @classmethod
    def from_world(cls, world: object, **kwargs: float) -> GridPlanner:
        """A planner over a ``dsh.sim.World``'s walls and boxes."""
        lines = np.asarray(world.lines(), dtype=np.float64).reshape(-1, 4)  # type: ignore[attr-defined]
        boxes = np.asarray(world.boxes(), dtype=np.float64).reshape(-1, 4, 2)  # type: ignore[attr-defined]
        sides = [np.hstack([b, np.roll(b, -1, axis=0)]) for b in boxes]
        planner = cls(np.vstack([lines, *sides]) if sides else lines, **kwargs)
        for goal in getattr(world, "goals", list)():
            planner.goals.setdefault(goal.name, (float(goal.pose.x), float(goal.pose.y)))
        return planner

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        c = int(round((x - self.origin[0]) / self.resolution))
        r = int(round((y - self.origin[1]) / self.resolution))
        return r, c

    def _xy(self, cell: tuple[int, int]) -> tuple[float, float]:
        r, c = cell
        return (
            float(self.origin[0] + c * self.resolution),
            float(self.origin[1] + r * self.resolution),
        )

    def _inside(self, cell: tuple[int, int]) -> bool:
        return 0 <= cell[0] < self.shape[0] and 0 <= cell[1] < self.shape[1]

    def _mark(self, points: npt.NDArray[np.float64]) -> None:
        if len(points) == 0:
            return
        cells = np.round((points - self.origin) / self.resolution).astype(int)
        ok = (cells[:, 0] >= 0) & (cells[:, 0] < self.shape[1])
        ok &= (cells[:, 1] >= 0) & (cells[:, 1] < self.shape[0])
        self.walls[cells[ok, 1], cells[ok, 0]] = True

    def _inflate(self) -> None:
        """Blocked cells: within ``clearance`` of a wall cell (a disc dilation)."""
        k = int(math.ceil(self.clearance / self.resolution))
        blocked = self.walls.copy()
        rows, cols = self.shape
        for dr in range(-k, k + 1):
            for dc in range(-k, k + 1):
                if dr * dr + dc * dc > k * k or (dr == 0 and dc == 0):
                    continue
                src = self.walls[max(0, -dr) : rows - max(0, dr), max(0, -dc) : cols - max(0, dc)]
                blocked[max(0, dr) : rows - max(0, -dr), max(0, dc) : cols - max(0, -dc)] |= src
        self.blocked = blocked

    def _within(self, clearance: float) -> npt.NDArray[np.bool_]:
        """The cells whose centre lies within ``clearance`` m of a point of the map's walls or
        of what was added, measured exactly (a wall cell's disc is up to half a cell off)."""
        points = np.vstack((self._points, self._added))
        cells = np.round((points - self.origin) / self.resolution).astype(int)
        rows, cols = self.shape
        near = np.zeros(self.shape, dtype=bool)
        k = int(math.ceil(clearance / self.resolution + 0.75))  # a point is off its cell
        for dr in range(-k, k + 1):
            for dc in range(-k, k + 1):
                c, r = cells[:, 0] + dc, cells[:, 1] + dr
                centre = self.origin + self.resolution * np.column_stack((c, r))
                ok = ((centre - points) ** 2).sum(axis=1) <= clearance**2
                ok &= (c >= 0) & (c < cols) & (r >= 0) & (r < rows)
                near[r[ok], c[ok]] = True
        return near

    def add_obstacles(self, points: Iterable[tuple[float, float]]) -> None:
        """Obstacles met on the way (map frame); later plans go round them."""
        pts = np.asarray(list(points), dtype=np.float64).reshape(-1, 2)
        self._added = np.vstack((self._added, pts))
        self.wall_points.add(pts)
        self._mark(pts)
        self._inflate()

    def forget_obstacles(self) -> None:
        """Back to the map's own walls: what was added may have moved away (a person, a robot)."""
        self.walls = self._map_walls.copy()
        self._added = np.zeros((0, 2))
        self.wall_points.forget()
        self._inflate()

    def walls_near(self, x: float, y: float, radius: float) -> npt.NDArray[np.float64]:
        """The points (map frame, an (M, 2) array, 5 cm apart along walls) of the map's walls
        and boxes, and of the obstacles added since, within ``radius`` m of (``x``, ``y``)."""
        return self.wall_points.near(x, y, radius)

    def unknown(self, points: npt.ArrayLike, within: float = 0.15) -> npt.NDArray[np.float64]:
        """Those of ``points`` (map frame) farther than ``within`` m from everything the planner
        knows (the map's walls and boxes, and what was added): what is new to it."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        keep = [len(self.walls_near(float(x), float(y), within)) == 0 for x, y in pts]
        return pts[np.asarray(keep, dtype=bool)] if len(pts) else pts

    def clear_line(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        """Whether the straight way from ``a`` to ``b`` keeps the clearance from every wall
        (the cells next to ``a`` aside: the robot may stand in a wall's band)."""
        s, g = self._cell(*a), self._cell(*b)
        if not (self._inside(s) and self._inside(g)):
            return False
        return _core.plan_clear_line(self.blocked, s, g)

    def free(self, x: float, y: float) -> bool:
        cell = self._cell(x, y)
        return self._inside(cell) and not self.blocked[cell]

    def leading_to(
        self, goal: tuple[float, float], points: Iterable[tuple[float, float]]
    ) -> list[bool]:
        """For each of ``points``, whether it is free and a route keeping the clearance leads
        from it to ``goal`` (one fill from the goal, not a search per point)."""
        g = self._cell(*goal)
        if not self._inside(g) or self.blocked[g]:
            return [False for _ in points]
        region = _region(self.blocked, g)
        return [self.free(x, y) and bool(region[self._cell(x, y)]) for x, y in points]

    def plan(
        self,
        start: tuple[float, float],
        goal: tuple[float, float],
        clearance: float | None = None,
    ) -> list[tuple[float, float]] | None:
        """Waypoints from ``start`` to ``goal`` (the goal last), or None if no route exists.
        The route keeps the planner's clearance, cell by cell; or, given ``clearance``, every
        cell of it keeps that much from walls and marks, measured exactly (for a narrower way
        than the grid's own would let through, whose cells may be half a cell nearer)."""
        s, g = self._cell(*start), self._cell(*goal)
        blocked = self.blocked if clearance is None else self._within(clearance)
        if not self._inside(g) or blocked[g]:
            return None
        # The robot may stand beyond the grid's margin (round a box outside the building, where
        # the floor is open): the route starts at the grid's nearest cell. It may stand inside
        # the inflated band next to a wall: the route leaves it first, straight out to the
        # nearest free cell, rather than grazing the wall.
        edge = (min(max(s[0], 0), self.shape[0] - 1), min(max(s[1], 0), self.shape[1] - 1))
        reach = int(math.ceil(1.0 / self.resolution))
        out = edge if not blocked[edge] else _nearest(blocked, edge, reach)
        if out is None:
            return None
        cells = _core.plan_astar(blocked, out, g)
        if cells is None:
            return None
        waypoints = [self._xy(c) for c in _core.plan_prune(blocked, cells)[1:]]
        if out != s:
            waypoints.insert(0, self._xy(out))
        goal_xy = (float(goal[0]), float(goal[1]))
        # The last waypoint is the goal itself (also when start and goal share a cell).
        return [*waypoints[:-1], goal_xy]


def _region(blocked: npt.NDArray[np.bool_], cell: tuple[int, int]) -> npt.NDArray[np.bool_]:
    """The free cells connected to ``cell`` (a free one): a breadth-first fill, 4-connected,
    which reaches what A*'s moves do (a diagonal needs both side cells free)."""
    rows, cols = blocked.shape
    padded = np.ones((rows + 2, cols + 2), dtype=bool)
    padded[1:-1, 1:-1] = blocked
    wall = padded.ravel().tolist()
    width = cols + 2
    first = (cell[0] + 1) * width + cell[1] + 1
    wall[first] = True
    seen, frontier = [first], [first]
    while frontier:
        nxt = []
        for i in frontier:
            for n in (i - width, i + width, i - 1, i + 1):
                if not wall[n]:
                    wall[n] = True
                    nxt.append(n)
        seen.extend(nxt)
        frontier = nxt
    region = np.zeros(padded.size, dtype=bool)
    region[seen] = True
    return region.reshape(padded.shape)[1:-1, 1:-1]


def _nearest(
    blocked: npt.NDArray[np.bool_], cell: tuple[int, int], reach: int
) -> tuple[int, int] | None:
    """The free cell nearest to ``cell`` within ``reach`` cells, or None."""
    r, c = cell
    rows, cols = blocked.shape
    r0, c0 = max(0, r - reach), max(0, c - reach)
    free_r, free_c = np.nonzero(~blocked[r0 : r + reach + 1, c0 : c + reach + 1])
    if len(free_r) == 0:
        return None
    d = (free_r + r0 - r) ** 2 + (free_c + c0 - c) ** 2
    k = int(np.argmin(d))
    return int(free_r[k] + r0), int(free_c[k] + c0)


def _sample_segments(seg: npt.NDArray[np.float64], step: float) -> npt.NDArray[np.float64]:
    if len(seg) == 0:
        return np.zeros((0, 2))
    out = []
    for x1, y1, x2, y2 in seg:
        n = max(2, int(math.hypot(x2 - x1, y2 - y1) / step) + 2)
        t = np.linspace(0.0, 1.0, n)
        out.append(np.column_stack((x1 + (x2 - x1) * t, y1 + (y2 - y1) * t)))
    return np.vstack(out)
