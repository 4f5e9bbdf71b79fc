"""Benchmark: a 1000 x 1000 roof height map from 10,000 poses, roadform (C) vs NumPy.

Both compute the same exact per-pose top of the head's solid of revolution
(crown ball + cone frustum + back disc, closed form per grid node) over each
pose's bounding box; NumPy is vectorised over chunks of poses x nodes (peak
memory well under 4 GB).  The poses are a roof pass: 20 feed steps of
0.55 m, each a slew sweep of 500 poses across the roadway at 42 deg lift.

    python benchmarks/bench_surface.py
"""

import math
import time

import numpy as np

from roadform import forward_kinematics, presets
from roadform.surface import head_solid, roof_surface


def poses(n_steps=20, n_slew=500):
    cfg = presets.EBZ200
    t1 = np.linspace(-0.32, 0.32, n_slew)
    k = np.arange(n_steps)
    # boustrophedon: alternate the slew direction from one feed step to the next
    T1 = np.where((k % 2 == 0)[:, None], t1[None, :], t1[::-1][None, :])
    D0 = np.repeat(k * cfg.operation.feed_step, n_slew).reshape(n_steps, n_slew)
    return cfg, T1.ravel(), np.full(T1.size, math.radians(42.0)), D0.ravel()


def numpy_roof(solid, origin, axis, x, y, chunk=8):
    """Reference: the exact top of every pose over its bounding box, NumPy-vectorised."""
    r1, a1, R1, a2, R2 = solid
    k = (R2 - R1) / (a1 - a2)
    c0, kk = R1 + k * a1, 1.0 + k * k
    rmax = max(r1, R1, R2)
    z = np.full((y.size, x.size), -np.inf)
    dx, dy = x[1] - x[0], y[1] - y[0]
    # fixed-size window (the largest bounding box) around each pose's crown
    half = rmax + abs(a2)  # the head lies within this distance of its mid-axis point
    wi, wj = min(int(2 * half / dx) + 2, x.size), min(int(2 * half / dy) + 2, y.size)
    ci = np.arange(wi)
    cj = np.arange(wj)
    for s in range(0, origin.shape[0], chunk):
        o, u = origin[s:s + chunk], axis[s:s + chunk]
        mid = o + 0.5 * a2 * u
        i0 = np.clip(np.round((mid[:, 0] - half - x[0]) / dx).astype(int), 0, x.size - wi)
        j0 = np.clip(np.round((mid[:, 1] - half - y[0]) / dy).astype(int), 0, y.size - wj)
        II = i0[:, None, None] + ci[None, None, :]
        JJ = j0[:, None, None] + cj[None, :, None]
        X = x[II] - o[:, 0, None, None]
        Y = y[JJ] - o[:, 1, None, None]
        ux, uy, uz = (u[:, c, None, None] for c in range(3))
        b0 = X * ux + Y * uy
        rr = X * X + Y * Y
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / uz
            best = np.full(b0.shape, -np.inf)
            for alo, ahi, A, B, C in (
                    (a1, 0.0, np.ones_like(uz), r1 * uz, rr + 2 * r1 * b0),
                    (a2, a1, 1.0 - kk * uz * uz, uz * (c0 * k - kk * b0),
                     rr - kk * b0 * b0 + 2 * c0 * k * b0 - c0 * c0)):
                tl = np.where(uz > 0, (alo - b0) * inv, (ahi - b0) * inv)
                th = np.where(uz > 0, (ahi - b0) * inv, (alo - b0) * inv)
                A = np.broadcast_to(A, b0.shape)
                disc = B * B - A * C
                sq = np.sqrt(np.maximum(disc, 0.0))
                q = -(B + np.copysign(sq, B))
                ra, rb = q / A, np.where(q != 0, C / q, q / A)
                rlo, rhi = np.minimum(ra, rb), np.maximum(ra, rb)
                # A > 0: interval [rlo, rhi]; A < 0: rays outside (rlo, rhi)
                top_pos = np.where((disc >= 0) & (np.maximum(rlo, tl) <= np.minimum(rhi, th)),
                                   np.minimum(rhi, th), -np.inf)
                top_neg = np.where((disc < 0) | (th >= rhi), th,
                                   np.where(tl <= np.minimum(rlo, th), np.minimum(rlo, th), -np.inf))
                top = np.where(A > 0, top_pos, top_neg)
                best = np.maximum(best, top)
        zz = o[:, 2, None, None] + best
        np.maximum.at(z, (JJ.repeat(wi, axis=2), np.broadcast_to(II, zz.shape)), zz)
    return np.ma.masked_invalid(np.where(np.isfinite(z), z, np.nan))


def main():
    cfg, t1, t2, d0 = poses()
    pose = forward_kinematics(cfg.machine, t1, t2, 0.0, d0)
    o = pose.position
    x = np.linspace(o[:, 0].min() - 0.5, o[:, 0].max() + 0.5, 1000)
    y = np.linspace(o[:, 1].min() - 1.2, o[:, 1].max() + 0.5, 1000)
    print(f"{t1.size} poses, grid {x.size} x {y.size}: X [{x[0]:.3f}, {x[-1]:.3f}] m, "
          f"Y [{y[0]:.3f}, {y[-1]:.3f}] m")
    t = time.perf_counter()
    surf = roof_surface(cfg, t1, t2, 0.0, d0, x, y)
    t_c = time.perf_counter() - t
    t = time.perf_counter()
    ref = numpy_roof(head_solid(cfg.head), np.ascontiguousarray(o), np.ascontiguousarray(pose.axis), x, y)
    t_np = time.perf_counter() - t
    both = surf.covered & ~np.ma.getmaskarray(ref)
    diff = float(np.max(np.abs(surf.h.data[both] - ref.data[both])))
    print(f"roadform (C): {t_c:.3f} s   NumPy: {t_np:.3f} s   ratio {t_np / t_c:.1f}x")
    print(f"max |difference| {diff:.3g} m over {both.sum()} nodes; "
          f"coverage equal: {bool(np.array_equal(surf.covered, ~np.ma.getmaskarray(ref)))}")


if __name__ == "__main__":
    main()
