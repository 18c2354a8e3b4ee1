"""The ``DATA`` points of an ARIA map file, which the simulator does not hand out.

The file is untrusted: it is read up to a size cap, lines that are not two numbers are
skipped and counted, and at most ``limit`` points are kept (evenly thinned).
"""

from __future__ import annotations

import math
import os

import numpy as np
import numpy.typing as npt

from dsh.errors import DshOSError

MAX_BYTES = 64 * 1024 * 1024
SECTIONS = ("LINES", "DATA")


def data_points(
    path: str | os.PathLike[str], limit: int = 200_000
) -> tuple[npt.NDArray[np.float64], int]:
    """The map's DATA points in metres, an (n, 2) array, and how many lines were skipped.

    Raises OSError when the file cannot be read or is larger than ``MAX_BYTES``.
    """
    if os.path.getsize(path) > MAX_BYTES:
        raise DshOSError(f"{os.fspath(path)}: map larger than {MAX_BYTES} bytes")
    points: list[tuple[float, float]] = []
    skipped = 0
    section = None
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            word = line.strip()
            if word in SECTIONS:
                section = word
                continue
            if section != "DATA" or not word:
                continue
            parts = word.split()
            try:
                x, y = float(parts[0]), float(parts[1])
            except (IndexError, ValueError):
                skipped += 1
                continue
            if len(parts) != 2 or not (math.isfinite(x) and math.isfinite(y)):
                skipped += 1
                continue
            points.append((x / 1000.0, y / 1000.0))  # ARIA maps are in millimetres
    out = np.array(points, dtype=np.float64).reshape(-1, 2)
    if len(out) > limit:
        out = out[np.linspace(0, len(out) - 1, limit).astype(np.int64)]
    return out, skipped
