"""Polyline paths with arc length: the one geometric primitive of the simulator.

Every lane, every vehicle route and every ego route is a :class:`Path`, sampled at about 1 m.
Conventions follow highway-env: x to the right, y down (screen axes); heading is the angle from
+x; the lateral offset is positive to the right of the heading, ``p + lat * (-sin h, cos h)``.
"""
from __future__ import annotations

import functools

import numpy as np


def _resample(pts: np.ndarray, ds: float) -> np.ndarray:
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 1e-6])
    pts = pts[keep]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    n = max(2, int(np.ceil(s[-1] / ds)) + 1)
    si = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(si, s, pts[:, 0]), np.interp(si, s, pts[:, 1])], axis=1)


class Path:
    """A directed polyline. ``xy`` (N,2), ``s`` (N,), ``heading`` (N,), ``length``, ``width``."""

    def __init__(self, pts, width: float = 3.6, ds: float = 1.0, name: str = ""):
        self.xy = _resample(np.asarray(pts, dtype=float), ds)
        d = np.diff(self.xy, axis=0)
        self.seg_len = np.linalg.norm(d, axis=1)
        self.s = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.length = float(self.s[-1])
        h = np.arctan2(d[:, 1], d[:, 0])
        self.seg_heading = h
        self.heading = np.concatenate([h, h[-1:]])
        self.width = float(width)
        self.name = name
        self._dir = d / self.seg_len[:, None]
        # segment starts and directions as contiguous x / y arrays, for the nearest-segment search
        self._ax, self._ay = np.ascontiguousarray(self.xy[:-1, 0]), np.ascontiguousarray(self.xy[:-1, 1])
        self._dx, self._dy = np.ascontiguousarray(self._dir[:, 0]), np.ascontiguousarray(self._dir[:, 1])

    # ----------------------------------------------------------------- queries
    @functools.cached_property
    def bbox(self) -> tuple[float, float, float, float]:
        """``(x0, y0, x1, y1)``: the bounding box of the samples."""
        lo, hi = self.xy.min(axis=0), self.xy.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def at(self, s) -> tuple[np.ndarray, np.ndarray]:
        """Position(s) and heading(s) at arc length ``s`` (extrapolated linearly past the ends)."""
        s = np.asarray(s, dtype=float)
        # np.minimum/np.maximum rather than np.clip: the same values, without np.clip's Python overhead
        i = np.minimum(np.maximum(self.s.searchsorted(s, side="right") - 1, 0), len(self.seg_len) - 1)
        ds = s - self.s[i]
        xy = self.xy[i] + self._dir[i] * ds[..., None]
        return xy, self.seg_heading[i]

    def _segment(self, s: float) -> int:
        """The segment :meth:`at` uses for one arc length ``s``."""
        return min(max(int(self.s.searchsorted(s, side="right")) - 1, 0), len(self.seg_len) - 1)

    def point_at(self, s: float) -> np.ndarray:
        """``at(np.array([s]))[0][0]`` for one arc length: the (2,) position, without the array round trip."""
        i = self._segment(s)
        return self.xy[i] + self._dir[i] * (float(s) - self.s[i])

    def pose(self, s, lat=0.0) -> tuple[np.ndarray, np.ndarray]:
        xy, h = self.at(s)
        lat = np.asarray(lat, dtype=float)
        n = np.stack([-np.sin(h), np.cos(h)], axis=-1)
        return xy + n * lat[..., None], h

    def project(self, xy) -> tuple[np.ndarray, np.ndarray]:
        """Arc length and signed lateral offset of point(s) ``xy`` (M,2) on the path.

        Points beyond the ends get ``s`` < 0 or > length (extrapolated along the end segments).
        """
        return self._project(np.atleast_2d(np.asarray(xy, dtype=float)), 0, len(self.seg_len))

    def project_window(self, xy, s_lo: float, s_hi: float) -> tuple[np.ndarray, np.ndarray]:
        """Like :meth:`project`, restricted to the part of the path between s_lo and s_hi (its
        first and last segments extrapolate, as a path's end segments do)."""
        i0 = max(0, int(self.s.searchsorted(s_lo)) - 1)
        i1 = min(len(self.s), int(self.s.searchsorted(s_hi)) + 2)
        if i1 - i0 < 2:
            return self.project(xy)
        return self._project(np.atleast_2d(np.asarray(xy, dtype=float)), i0, i1 - 1)

    def _project(self, p: np.ndarray, g0: int, g1: int) -> tuple[np.ndarray, np.ndarray]:
        """Project points ``p`` (M,2) on segments ``g0 .. g1-1``: each point takes the nearest
        segment (the first of equally near ones), its arc length and lateral offset there.

        x and y are kept apart (contiguous (M, S) arrays): the same elementwise arithmetic as
        ``np.einsum`` over (M, S, 2) arrays on this project's machines, in fewer passes."""
        ax, ay, dx, dy = self._ax[g0:g1], self._ay[g0:g1], self._dx[g0:g1], self._dy[g0:g1]
        ln = self.seg_len[g0:g1]
        if len(p) == 1:                      # the common case, with fewer numpy calls
            rx, ry = p[0, 0] - ax, p[0, 1] - ay
            t = rx * dx + ry * dy
            tc = np.minimum(np.maximum(t, 0.0), ln)
            qx, qy = rx - tc * dx, ry - tc * dy
            k = int(np.argmin(qx * qx + qy * qy))
            j, tj = g0 + k, t[k]
            if j > g0 and tj < 0:
                tj = 0.0
            if j < g1 - 1 and tj > self.seg_len[j]:
                tj = self.seg_len[j]
            return (np.array([self.s[j] + tj]),
                    np.array([-rx[k] * self._dir[j, 1] + ry[k] * self._dir[j, 0]]))
        rx = p[:, 0:1] - ax                                   # M,S
        ry = p[:, 1:2] - ay
        t = rx * dx + ry * dy                                 # along each segment
        tc = np.minimum(np.maximum(t, 0.0), ln)               # = np.clip, faster
        px = rx - tc * dx
        py = ry - tc * dy
        k = np.argmin(px * px + py * py, axis=1)
        m = np.arange(len(p))
        j = g0 + k
        tj = t[m, k]
        # only extrapolate on the end segments
        tj = np.where((j > g0) & (tj < 0), 0.0, tj)
        tj = np.where((j < g1 - 1) & (tj > self.seg_len[j]), self.seg_len[j], tj)
        s = self.s[j] + tj
        lat = -rx[m, k] * self._dir[j, 1] + ry[m, k] * self._dir[j, 0]
        return s, lat

    def heading_at(self, s) -> np.ndarray:
        return self.at(s)[1]

    def heading_at_scalar(self, s: float) -> float:
        """``heading_at(np.array([s]))[0]`` for one arc length, without the array round trip."""
        return self.seg_heading[self._segment(s)]

    def sub(self, s0: float, s1: float, name: str | None = None) -> "Path":
        s0, s1 = max(0.0, s0), min(self.length, s1)
        inner = self.xy[(self.s > s0) & (self.s < s1)]
        pts = np.concatenate([self.at(np.array([s0]))[0], inner, self.at(np.array([s1]))[0]])
        return Path(pts, self.width, name=name or self.name)

    def offset(self, lat: float, name: str = "") -> "Path":
        xy, _ = self.pose(self.s, np.full(len(self.s), lat))
        return Path(xy, self.width, name=name)


def concat(paths: list[Path], name: str = "") -> Path:
    """Join paths end to start (dropping duplicated joints)."""
    pts = [paths[0].xy]
    for p in paths[1:]:
        pts.append(p.xy[1:] if np.linalg.norm(p.xy[0] - pts[-1][-1]) < 1e-3 else p.xy)
    return Path(np.concatenate(pts), paths[0].width, name=name)


def box_gap(p: tuple, q: tuple) -> float:
    """How far apart two ``(x0, y0, x1, y1)`` boxes are along x or y, whichever is more
    (negative where they overlap on both): a lower bound on the distance between their points."""
    return max(p[0] - q[2], q[0] - p[2], p[1] - q[3], q[1] - p[3])


def straight(p0, p1, ds: float = 1.0) -> np.ndarray:
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    n = max(2, int(np.ceil(np.linalg.norm(p1 - p0) / ds)) + 1)
    return p0 + (p1 - p0) * np.linspace(0, 1, n)[:, None]


def arc(center, radius: float, a0: float, a1: float, ds: float = 1.0) -> np.ndarray:
    """Points on a circle from angle a0 to a1 (radians, screen axes; a1 < a0 turns the other way)."""
    n = max(2, int(np.ceil(abs(a1 - a0) * radius / ds)) + 1)
    a = np.linspace(a0, a1, n)
    return np.asarray(center, float) + radius * np.stack([np.cos(a), np.sin(a)], axis=1)


def smoothstep_shift(path: Path, s0: float, s1: float, lat0: float, lat1: float) -> np.ndarray:
    """Points of ``path`` with a lateral offset that moves smoothly from lat0 (before s0) to lat1 (after s1)."""
    u = np.clip((path.s - s0) / max(s1 - s0, 1e-6), 0, 1)
    w = u * u * (3 - 2 * u)
    lat = lat0 + (lat1 - lat0) * w
    xy, _ = path.pose(path.s, lat)
    return xy


def box_corners(xy, heading, length, width) -> np.ndarray:
    """Corners (…,4,2) of oriented boxes."""
    xy = np.asarray(xy, float)
    c, s = np.cos(heading), np.sin(heading)
    f = np.stack([c, s], -1)[..., None, :]
    l = np.stack([-s, c], -1)[..., None, :]
    sx = np.array([1, 1, -1, -1])[:, None] * 0.5
    sy = np.array([1, -1, -1, 1])[:, None] * 0.5
    L = np.asarray(length, float)[..., None, None]
    W = np.asarray(width, float)[..., None, None]
    return xy[..., None, :] + f * sx * L + l * sy * W


def curvature_speed(path: Path, a_lat: float, v_cap: float = 40.0) -> np.ndarray:
    """Highest speed at each path sample that keeps lateral acceleration below ``a_lat``."""
    dh = np.diff(np.unwrap(path.heading))
    ds = np.maximum(np.diff(path.s), 1e-6)
    k = np.abs(np.concatenate([dh / ds, [0.0]]))
    # smooth over +-3 m so polyline kinks do not read as sharp curves
    k = np.convolve(k, np.ones(7) / 7, mode="same")
    return np.minimum(v_cap, np.sqrt(a_lat / np.maximum(k, 1e-6)))
