"""Scene geometry as plain numpy arrays, in metres (z up): no viser, no browser.

Walls, boxes and the robot become triangle meshes (vertices (V, 3) float32, faces (F, 3)
uint32); sensors become line segments (N, 2, 3) with per-vertex colours, or points (N, 3).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

Mesh = tuple[npt.NDArray[np.float32], npt.NDArray[np.uint32]]

WALL_HEIGHT = 0.8
WALL_THICKNESS = 0.05
BOX_HEIGHT = 0.5
SONAR_HALF_ANGLE = math.radians(12.5)

# A box's 12 triangles over its 8 corners: 0-3 the bottom ring, 4-7 the top ring, wound
# counter-clockwise seen from outside when the ring is counter-clockwise seen from above.
_BOX_FACES = np.array(
    [
        [0, 2, 1], [0, 3, 2],  # bottom
        [4, 5, 6], [4, 6, 7],  # top
        [0, 1, 5], [0, 5, 4],
        [1, 2, 6], [1, 6, 5],
        [2, 3, 7], [2, 7, 6],
        [3, 0, 4], [3, 4, 7],
    ],
    dtype=np.uint32,
)  # fmt: skip


def _ccw(ring: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The ring counter-clockwise (seen from above), so that faces point outwards."""
    x, y = ring[:, 0], ring[:, 1]
    area = np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    return ring if area >= 0 else ring[::-1]


def quads_to_mesh(quads: npt.ArrayLike, height: float, z0: float = 0.0) -> Mesh:
    """Extrude (n, 4, 2) floor quadrilaterals from ``z0`` to ``z0 + height``."""
    q = np.asarray(quads, dtype=np.float64).reshape(-1, 4, 2)
    n = len(q)
    vertices = np.empty((n, 8, 3), dtype=np.float32)
    for i in range(n):
        ring = _ccw(q[i])
        vertices[i, :4, :2] = ring
        vertices[i, 4:, :2] = ring
    vertices[:, :4, 2] = z0
    vertices[:, 4:, 2] = z0 + height
    faces = (_BOX_FACES[None, :, :] + 8 * np.arange(n, dtype=np.uint32)[:, None, None]).reshape(
        -1, 3
    )
    return vertices.reshape(-1, 3), faces


def wall_quads(lines: npt.ArrayLike, thickness: float = WALL_THICKNESS) -> npt.NDArray[np.float64]:
    """Each (x1, y1, x2, y2) segment as a floor rectangle ``thickness`` wide; degenerate
    (zero-length) segments are dropped."""
    seg = np.asarray(lines, dtype=np.float64).reshape(-1, 4)
    seg = seg[np.all(np.isfinite(seg), axis=1)]
    a, b = seg[:, :2], seg[:, 2:]
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    keep = length > 1e-9
    a, b, d, length = a[keep], b[keep], d[keep], length[keep]
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1) / length[:, None] * (thickness / 2)
    return np.stack([a - normal, b - normal, b + normal, a + normal], axis=1)


def wall_mesh(
    lines: npt.ArrayLike, height: float = WALL_HEIGHT, thickness: float = WALL_THICKNESS
) -> Mesh:
    """The map's wall segments as thin boxes ``height`` high: 8 vertices and 12 faces each."""
    return quads_to_mesh(wall_quads(lines, thickness), height)


def box_mesh(boxes: npt.ArrayLike, height: float = BOX_HEIGHT) -> Mesh:
    """The map's (n, 4, 2) box obstacles as solid boxes ``height`` high."""
    return quads_to_mesh(boxes, height)


def points_3d(points: npt.ArrayLike, z: float = 0.05) -> npt.NDArray[np.float32]:
    """(n, 2) floor points lifted to height ``z`` as (n, 3)."""
    p = np.asarray(points, dtype=np.float32).reshape(-1, 2)
    return np.column_stack([p, np.full(len(p), z, dtype=np.float32)])


def prism(ring: npt.ArrayLike, z0: float, z1: float) -> Mesh:
    """A convex floor polygon extruded from ``z0`` to ``z1``, capped top and bottom."""
    r = _ccw(np.asarray(ring, dtype=np.float64).reshape(-1, 2))
    n = len(r)
    vertices = np.concatenate(
        [np.column_stack([r, np.full(n, z0)]), np.column_stack([r, np.full(n, z1)])]
    ).astype(np.float32)
    faces = []
    for i in range(1, n - 1):  # caps as fans from vertex 0
        faces += [[0, i + 1, i], [n, n + i, n + i + 1]]
    for i in range(n):
        j = (i + 1) % n
        faces += [[i, j, n + j], [i, n + j, n + i]]
    return vertices, np.array(faces, dtype=np.uint32)


def merge(meshes: Sequence[Mesh]) -> Mesh:
    """One mesh from several (faces renumbered)."""
    vertices, faces, offset = [], [], 0
    for v, f in meshes:
        vertices.append(v)
        faces.append(f + offset)
        offset += len(v)
    return np.concatenate(vertices).astype(np.float32), np.concatenate(faces).astype(np.uint32)


def octagon(length: float, width: float, chamfer: float) -> npt.NDArray[np.float64]:
    """A rectangle ``length`` x ``width`` centred on the origin with its corners cut."""
    hx, hy, c = length / 2, width / 2, chamfer
    return np.array(
        [[hx, -hy + c], [hx, hy - c], [hx - c, hy], [-hx + c, hy],
         [-hx, hy - c], [-hx, -hy + c], [-hx + c, -hy], [hx - c, -hy]]
    )  # fmt: skip


def wheel(y: float, radius: float, width: float, sides: int = 12) -> Mesh:
    """A wheel on the y axis at lateral offset ``y``: a ``sides``-gon prism along y."""
    a = np.linspace(0, 2 * math.pi, sides, endpoint=False)
    ring = np.column_stack([radius * np.cos(a), radius * np.sin(a)])  # in the x-z plane
    v, f = prism(ring, y - width / 2, y + width / 2)
    # The prism is built along z: map (x, z_as_y, extrusion) -> (x, extrusion, z).
    out = np.column_stack([v[:, 0], v[:, 2], v[:, 1] + radius]).astype(np.float32)
    return out, f[:, ::-1].copy()


def pioneer(sonar_poses: npt.ArrayLike) -> dict[str, tuple[Mesh, tuple[int, int, int]]]:
    """A Pioneer 2-DX in its own frame: octagon body, two wheels and a caster, a sonar disc
    at each mount; by part name, each with its colour."""
    body = prism(octagon(0.44, 0.38, 0.09), 0.06, 0.24)
    deck = prism(octagon(0.40, 0.34, 0.08), 0.24, 0.26)
    wheels = merge([wheel(0.19, 0.083, 0.04), wheel(-0.19, 0.083, 0.04)])
    caster = prism(octagon(0.05, 0.05, 0.015), 0.0, 0.06)
    caster = (caster[0] + np.array([-0.17, 0, 0], dtype=np.float32), caster[1])
    discs = []
    for x, y, heading in np.asarray(sonar_poses, dtype=np.float64).reshape(-1, 3):
        c, s = math.cos(heading), math.sin(heading)
        # A small plate facing outwards along the disc's heading.
        corners = [(x + c * dx - s * dy, y + s * dx + c * dy) for dx, dy in _DISC]
        discs.append(prism(np.array(corners), 0.16, 0.21))
    parts: dict[str, tuple[Mesh, tuple[int, int, int]]] = {
        "body": (merge([body, caster]), (200, 40, 30)),
        "deck": (deck, (40, 40, 40)),
        "wheels": (wheels, (25, 25, 25)),
    }
    if discs:
        parts["sonar_ring"] = (merge(discs), (212, 175, 55))
    return parts


_DISC = [(-0.005, -0.02), (0.01, -0.02), (0.01, 0.02), (-0.005, 0.02)]


def range_colors(ranges: npt.ArrayLike, max_range: float) -> npt.NDArray[np.uint8]:
    """Red when close, through yellow, to green at ``max_range``: (n, 3) uint8."""
    r = np.clip(np.nan_to_num(np.asarray(ranges, dtype=np.float64), nan=max_range), 0, max_range)
    f = r / max_range if max_range > 0 else np.ones_like(r)
    red = np.where(f < 0.5, 1.0, 2.0 * (1.0 - f))
    green = np.where(f < 0.5, 2.0 * f, 1.0)
    return (np.column_stack([red, green, np.full_like(f, 0.15)]) * 255).astype(np.uint8)


def sonar_cones(
    poses: npt.ArrayLike,
    ranges: npt.ArrayLike,
    max_range: float = 5.0,
    half_angle: float = SONAR_HALF_ANGLE,
    z: float = 0.19,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.uint8]]:
    """Each disc's reading as a cone outline in the robot frame (two edges and the far
    chord, 3 segments per disc) coloured by range: points (3n, 2, 3), colours (3n, 2, 3)."""
    p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    r = np.clip(np.nan_to_num(np.asarray(ranges, dtype=np.float64), nan=max_range), 0, max_range)
    origin = np.column_stack([p[:, 0], p[:, 1]])
    ends = [
        origin + r[:, None] * np.column_stack([np.cos(p[:, 2] + s), np.sin(p[:, 2] + s)])
        for s in (-half_angle, half_angle)
    ]
    segments = np.stack(
        [np.stack([origin, ends[0]], 1), np.stack([origin, ends[1]], 1), np.stack(ends, 1)], 1
    ).reshape(-1, 2, 2)
    points = np.concatenate([segments, np.full((len(segments), 2, 1), z)], axis=2)
    colors = np.repeat(range_colors(r, max_range), 6, axis=0).reshape(-1, 2, 3)
    return points.astype(np.float32), colors


def laser_points(
    ranges: npt.ArrayLike, fov: float = math.pi, max_range: float = 32.0, z: float = 0.3
) -> npt.NDArray[np.float32]:
    """A scan from right to left over ``fov`` as (n, 3) points in the robot frame, without
    the readings at or beyond ``max_range`` (nothing hit)."""
    r = np.asarray(ranges, dtype=np.float64).ravel()
    if len(r) == 0:
        return np.zeros((0, 3), dtype=np.float32)
    a = np.linspace(-fov / 2, fov / 2, len(r)) if len(r) > 1 else np.zeros(1)
    keep = np.isfinite(r) & (r > 0) & (r < max_range)
    r, a = r[keep], a[keep]
    return np.column_stack([r * np.cos(a), r * np.sin(a), np.full(len(r), z)]).astype(np.float32)


def polyline(points: npt.ArrayLike, z: float = 0.02) -> npt.NDArray[np.float32]:
    """Consecutive (n, 2) floor points as (n - 1, 2, 3) segments at height ``z``."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return np.zeros((0, 2, 3), dtype=np.float32)
    p3 = np.column_stack([p, np.full(len(p), z)])
    return np.stack([p3[:-1], p3[1:]], axis=1).astype(np.float32)


def estimate_marks(
    pose: tuple[float, float, float],
    covariance: npt.ArrayLike,
    sigmas: float = 2.0,
    z: float = 0.04,
) -> npt.NDArray[np.float32]:
    """Line segments for a pose estimate: its heading (a 0.5 m stroke) and the ellipse of
    ``sigmas`` standard deviations of its position (the x, y block of ``covariance``)."""
    x, y, theta = pose
    cov = np.asarray(covariance, dtype=np.float64).reshape(3, 3)[:2, :2]
    values, vectors = np.linalg.eigh((cov + cov.T) / 2)
    radii = sigmas * np.sqrt(np.clip(values, 0.0, None))
    a = np.linspace(0.0, 2 * math.pi, 33)
    ring = (vectors @ (radii[:, None] * np.vstack((np.cos(a), np.sin(a))))).T + (x, y)
    stroke = [(x, y), (x + 0.5 * math.cos(theta), y + 0.5 * math.sin(theta))]
    return np.concatenate((polyline(ring, z), polyline(stroke, z)))


def yaw_quaternion(theta: float) -> tuple[float, float, float, float]:
    """The (w, x, y, z) rotation by ``theta`` about +z."""
    return (math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2))


def floor_hit(
    origin: Sequence[float], direction: Sequence[float], z: float = 0.0
) -> tuple[float, float] | None:
    """Where a ray meets the floor plane at height ``z``; None if it points away or the input
    is not finite."""
    try:
        o = [float(v) for v in origin]
        d = [float(v) for v in direction]
    except (TypeError, ValueError):
        return None
    if len(o) != 3 or len(d) != 3 or not all(map(math.isfinite, o + d)):
        return None
    if abs(d[2]) < 1e-9:
        return None
    t = (z - o[2]) / d[2]
    if t <= 0:
        return None
    return (o[0] + t * d[0], o[1] + t * d[1])
