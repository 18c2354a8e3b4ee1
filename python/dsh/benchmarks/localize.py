"""``dsh bench localize``: one Monte Carlo localization update (1000 particles) with the laser's
181 beams and with the 16 sonar discs, in Rust (``dsh._core.bench_localize``, the filter of
``Localize``), beside a straightforward numpy implementation of the same update measured in the
same run, on the same inputs.

An update is what ``Localize`` does when the robot has moved: sample the odometry motion model
for every particle, weigh them by the readings (the laser's likelihood field; the sonar's beam
model over the discs' cones), normalize the weights (tempered when too sharp, as dsh does),
compute the estimate, and resample. Both sides start from the same particles and read the same
likelihood field and cone table (exported by the Rust side); the log-likelihoods they compute
for those particles are compared as a check that it is the same update. numpy's estimate is
the plain weighted mean and covariance (dsh's picks the heaviest cluster first, which costs more).

Targets from issue 14: dsh at least 20x faster than numpy, and the laser update under 2 ms.
Beside the wall-clock medians, the CPU time of each side's thread (these machines are shared);
and for the sonar, numpy casting the discs' rays against the walls as a straightforward
implementation without the cone table would (what the table buys, not the same update).
"""

from __future__ import annotations

import argparse
import math
import time
from typing import Any

import numpy as np
import numpy.typing as npt

from dsh import _core
from dsh.benchmarks._stats import Report, quantile

Floats = npt.NDArray[np.float64]

TARGET_RATIO = 20.0
TARGET_LASER_MICROS = 2000.0


def _wrap(a: Floats | float) -> Any:
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def _motion(
    particles: Floats,
    step: tuple[float, float, float],
    alpha: list[float],
    rng: np.random.Generator,
) -> tuple[Floats, Floats, Floats]:
    """sample_motion_model_odometry (Probabilistic Robotics table 5.6), as AMCL samples it."""
    rot1, trans, rot2 = step
    a1, a2, a3, a4 = alpha
    r1 = min(abs(rot1), abs(float(_wrap(rot1 - math.pi))))
    r2 = min(abs(rot2), abs(float(_wrap(rot2 - math.pi))))
    sd1 = math.sqrt(a1 * r1 * r1 + a2 * trans * trans)
    sdt = math.sqrt(a3 * trans * trans + a4 * (r1 * r1 + r2 * r2))
    sd2 = math.sqrt(a1 * r2 * r2 + a2 * trans * trans)
    n = len(particles)
    x, y, th = particles[:, 0], particles[:, 1], particles[:, 2]
    d1 = rot1 - sd1 * rng.standard_normal(n)
    dt = trans - sdt * rng.standard_normal(n)
    d2 = rot2 - sd2 * rng.standard_normal(n)
    return x + dt * np.cos(th + d1), y + dt * np.sin(th + d1), _wrap(th + d1 + d2)


def _laser(x: Floats, y: Floats, th: Floats, run: dict[str, Any]) -> tuple[Floats, int]:
    """The likelihood field: every beam's end point looked up in the field's table."""
    mx, my, mt = run["mount"]
    c, s = np.cos(th), np.sin(th)
    sx, sy = x + c * mx - s * my, y + s * mx + c * my
    bearing = (th + mt)[:, None] + run["bearings"][None, :]
    ex = sx[:, None] + run["ranges"][None, :] * np.cos(bearing)
    ey = sy[:, None] + run["ranges"][None, :] * np.sin(bearing)
    field = run["field"]
    h, w = field.shape
    (x0, y0), res = run["field_origin"], run["field_resolution"]
    gx = np.floor((ex - x0) / res).astype(np.int64)
    gy = np.floor((ey - y0) / res).astype(np.int64)
    inside = (gx >= 0) & (gx < w) & (gy >= 0) & (gy < h)
    values = np.where(inside, field[np.clip(gy, 0, h - 1), np.clip(gx, 0, w - 1)], run["field_far"])
    return values.sum(axis=1), len(run["ranges"])


def _mixture(z: Floats, e: Floats, m: dict[str, float], zmax: float) -> Floats:
    """Thrun's beam model: hit, short, max-range miss and random."""
    z, e = np.clip(z, 0.0, zmax), np.clip(e, 0.0, zmax)
    sigma, lam = m["sigma_hit"], m["lambda_short"]
    hit = np.exp(-((z - e) ** 2) / (2 * sigma * sigma)) / (sigma * math.sqrt(2 * math.pi))
    with np.errstate(divide="ignore", invalid="ignore"):
        short = np.where((z <= e) & (e > 0), lam * np.exp(-lam * z) / (1.0 - np.exp(-lam * e)), 0.0)
    at_max = (z >= zmax - 0.01).astype(np.float64)
    return m["z_hit"] * hit + m["z_short"] * short + m["z_max"] * at_max + m["z_rand"] / zmax


def _sonar(x: Floats, y: Floats, th: Floats, run: dict[str, Any]) -> tuple[Floats, int]:
    """The beam model over the cone table: each disc's expected range, then the mixture."""
    ox, oy, ot = run["sonar_origins"].T
    z = run["sonar_ranges"]
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    dx = x[:, None] + c * ox - s * oy
    dy = y[:, None] + s * ox + c * oy
    heading = th[:, None] + ot
    (x0, y0), res = run["cone_origin"], run["cone_resolution"]
    h, w = run["cone_shape"]
    rays = run["cone_rays"]
    gx = np.floor((dx - x0) / res).astype(np.int64)
    gy = np.floor((dy - y0) / res).astype(np.int64)
    inside = (gx >= 0) & (gx < w) & (gy >= 0) & (gy < h)
    cell = np.clip(gy, 0, h - 1) * w + np.clip(gx, 0, w - 1)
    f = np.mod(heading, 2 * math.pi) * (rays / (2 * math.pi))
    whole = np.floor(f)
    t = f - whole
    b0 = whole.astype(np.int64) % rays
    table = run["cones"]
    e = (1 - t) * table[cell, b0] + t * table[cell, (b0 + 1) % rays]
    zmax = run["sonar_max_range"]
    e = np.where(inside, e, zmax)
    m = run["sonar_model"]
    reference = _mixture(np.array(zmax / 2), np.array(zmax / 2), m, zmax)
    return np.log(_mixture(z[None, :], e, m, zmax) / reference).sum(axis=1), len(z)


def _cast(ox: Floats, oy: Floats, heading: Floats, walls: Floats, zmax: float) -> Floats:
    """The nearest wall along each ray (``zmax`` if none within it): every ray against every
    wall, as straightforward numpy would."""
    dx, dy = np.cos(heading).ravel()[:, None], np.sin(heading).ravel()[:, None]
    px, py = ox.ravel()[:, None], oy.ravel()[:, None]
    ax, ay, bx, by = (walls[:, k][None, :] for k in range(4))
    ex, ey = bx - ax, by - ay
    denominator = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((ax - px) * ey - (ay - py) * ex) / denominator
        u = ((ax - px) * dy - (ay - py) * dx) / denominator
    hit = (np.abs(denominator) > 1e-12) & (t >= 0) & (u >= 0) & (u <= 1)
    return np.minimum(np.where(hit, t, zmax).min(axis=1), zmax).reshape(ox.shape)


def _sonar_cast(x: Floats, y: Floats, th: Floats, run: dict[str, Any]) -> tuple[Floats, int]:
    """The beam model with each disc's expected range cast against the walls (the nearest of
    its cone's rays) instead of read from the cone table."""
    ox, oy, ot = run["sonar_origins"].T
    z = run["sonar_ranges"]
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    dx = x[:, None] + c * ox - s * oy
    dy = y[:, None] + s * ox + c * oy
    heading = th[:, None] + ot
    zmax = run["sonar_max_range"]
    e = np.full(dx.shape, zmax)
    for bearing in run["cone_bearings"]:
        e = np.minimum(e, _cast(dx, dy, heading + bearing, run["walls"], zmax))
    m = run["sonar_model"]
    reference = _mixture(np.array(zmax / 2), np.array(zmax / 2), m, zmax)
    return np.log(_mixture(z[None, :], e, m, zmax) / reference).sum(axis=1), len(z)


def _weigh(log_likelihood: Floats, min_effective: float) -> tuple[Floats, float]:
    """Normalized weights of equal-weight particles, tempered (bisection) when fewer than
    ``min_effective`` of them would count."""

    def at(beta: float) -> tuple[Floats, float]:
        w = np.exp(beta * (log_likelihood - log_likelihood.max()))
        w /= w.sum()
        return w, 1.0 / float(np.sum(w * w))

    target = min_effective * len(log_likelihood)
    w, ess = at(1.0)
    if ess >= target:
        return w, 1.0
    lo, hi = 0.0, 1.0
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        if at(mid)[1] < target:
            hi = mid
        else:
            lo = mid
    return at(lo)[0], lo


def numpy_update(
    run: dict[str, Any], rng: np.random.Generator, cast: bool = False
) -> dict[str, Any]:
    """The whole update in numpy (the sonar's expected ranges cast against the walls when
    ``cast``); returns the new particles, estimate and fit."""
    particles = run["particles"]
    x, y, th = _motion(particles, run["step"], run["alpha"], rng)
    sensor = _laser if run["model"] == "laser" else _sonar_cast if cast else _sonar
    log_likelihood, beams = sensor(x, y, th, run)
    fit = float(np.mean(np.exp(log_likelihood / beams)))
    w, beta = _weigh(log_likelihood, run["min_effective"])
    mean = np.array([w @ x, w @ y, math.atan2(w @ np.sin(th), w @ np.cos(th))])
    d = np.stack([x - mean[0], y - mean[1], _wrap(th - mean[2])])
    covariance = (d * w) @ d.T
    cumulative = np.cumsum(w)
    pick = np.searchsorted(cumulative, rng.random(len(w)) * cumulative[-1], side="right")
    pick = np.minimum(pick, len(w) - 1)
    new = np.stack([x[pick], y[pick], th[pick]], axis=1)
    return {"particles": new, "mean": mean, "covariance": covariance, "fit": fit, "beta": beta}


def _agreement(run: dict[str, Any]) -> float:
    """Largest difference, per beam, between numpy's and dsh's log-likelihood of the starting
    particles."""
    p = run["particles"]
    sensor = _laser if run["model"] == "laser" else _sonar
    ours, beams = sensor(p[:, 0], p[:, 1], p[:, 2], run)
    return float(np.max(np.abs(ours - run["log_likelihood"]))) / beams


def run(argv: list[str]) -> int:
    """Parses ``argv`` (``[MAP] [--particles 1000] [--repeats 200] [--seed 0] [--json]``), runs
    the benchmark and prints its figures; returns the exit status."""
    p = argparse.ArgumentParser(prog="dsh bench localize", description=__doc__)
    p.add_argument("map", nargs="?", help="an ARIA .map file (default: the built-in office)")
    p.add_argument("--particles", type=int, default=1000, help="particles (default 1000)")
    p.add_argument("--repeats", type=int, default=200, help="updates timed per side (200)")
    p.add_argument("--seed", type=int, default=0, help="seed of both sides' noise (0)")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    args = p.parse_args(argv)
    report = Report("dsh bench localize", args.json)
    status = 0
    for model, what in (("laser", "181 laser beams"), ("sonar", "16 sonar discs")):
        try:
            result = _core.bench_localize(
                args.map,
                model=model,
                particles=args.particles,
                repeats=args.repeats,
                seed=args.seed,
            )
        except (OSError, ValueError) as e:
            print(f"dsh bench localize: {e}")
            return 1
        rng = np.random.default_rng(args.seed)
        numpy_update(result, rng)  # warm up
        micros = []
        cpu0 = time.thread_time()
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            numpy_update(result, rng)
            micros.append((time.perf_counter() - t0) * 1e6)
        numpy_cpu = (time.thread_time() - cpu0) * 1e6 / max(args.repeats, 1)
        ours = [float(m) for m in result["micros"]]
        dsh_median, numpy_median = quantile(ours, 0.5), quantile(micros, 0.5)
        ratio = numpy_median / dsh_median
        report.header(f"one update, {len(result['particles'])} particles, {what}", "numpy")
        report.row(
            "update (us, median)",
            f"{dsh_median:.0f}",
            f"{numpy_median:.0f}",
            f"{ratio:.1f}x",
            figures={
                f"{model}_dsh_us": dsh_median,
                f"{model}_numpy_us": numpy_median,
                f"{model}_ratio": ratio,
            },
        )
        report.row(
            "update (us, 90th percentile)",
            f"{quantile(ours, 0.9):.0f}",
            f"{quantile(micros, 0.9):.0f}",
        )
        dsh_cpu = result["cpu_micros"]
        if dsh_cpu:
            report.row(
                "update (CPU us of the thread, mean)",
                f"{dsh_cpu:.0f}",
                f"{numpy_cpu:.0f}",
                f"{numpy_cpu / dsh_cpu:.1f}x",
                figures={f"{model}_dsh_cpu_us": dsh_cpu, f"{model}_numpy_cpu_us": numpy_cpu},
            )
        if model == "sonar":
            casts = []
            for _ in range(max(3, args.repeats // 20)):
                t0 = time.perf_counter()
                numpy_update(result, rng, cast=True)
                casts.append((time.perf_counter() - t0) * 1e6)
            cast_median = quantile(casts, 0.5)
            report.row(
                f"  numpy casting rays at {len(result['walls'])} walls (no table)",
                "",
                f"{cast_median:.0f}",
                f"{cast_median / dsh_median:.0f}x",
                figures={"sonar_numpy_cast_us": cast_median},
            )
        report.row(
            "first update (us; sonar: cone table cold)",
            f"{result['cold_micros']:.0f}",
            figures={f"{model}_cold_us": result["cold_micros"]},
        )
        report.row(
            "likelihood tempered to the power",
            f"{result['tempering']:.3f}",
        )
        agreement = _agreement(result)
        report.row(
            "log-likelihood difference per beam (max)",
            f"{agreement:.2g}",
            figures={f"{model}_agreement": agreement},
        )
        target = f">= {TARGET_RATIO:.0f}x"
        if model == "laser":
            target += f", dsh < {TARGET_LASER_MICROS:.0f} us"
        met = ratio >= TARGET_RATIO and (model != "laser" or dsh_median < TARGET_LASER_MICROS)
        report.row("target (issue 14)", target, "", "met" if met else "NOT MET")
        if agreement > 0.05:
            report.note(f"  the two {model} updates disagree: {agreement:.3f} per beam")
            status = 1
    report.finish()
    return status
