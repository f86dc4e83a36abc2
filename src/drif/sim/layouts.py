"""Road layouts, our "towns": lane graphs built from :class:`~drif.sim.geometry.Path` segments.

A :class:`Layout` holds

* ``segments``: directed lane pieces with a start and an end node (the lane graph);
* ``paths``: named vehicle paths, each a chain of segments (what a vehicle drives end to end);
* ``lights`` and ``signs``: stop lines on paths (traffic lights with phases; stop / yield lines);
* ``conflicts``: for every pair of paths, the arc-length windows where they cross or merge
  without sharing a segment (computed from geometry, so any layout gets them for free);
* ``network``: the same lanes as a highway-env ``RoadNetwork`` (rendering, lane queries).

Six layouts: ``highway`` (straight or curved, optional lane drop), ``merge`` (on-ramp with an
acceleration lane), ``exit`` (highway exit), ``signalized`` (four-way junction with lights),
``priority`` (four-way junction, minor arms with stop or yield lines) and ``roundabout``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from highway_env.road.lane import LineType, PolyLaneFixedWidth
from highway_env.road.road import RoadNetwork

from drif.sim.geometry import Path, arc, box_gap, concat, straight

LANE_W = 3.6
C, S, N = LineType.CONTINUOUS_LINE, LineType.STRIPED, LineType.NONE


@dataclass
class Segment:
    name: str
    path: Path
    start: str
    end: str
    priority: int = 1
    lines: tuple = (S, S)
    speed_limit: float = 13.9


@dataclass
class StopLine:
    """A stop line on one or more paths. ``kind``: 'light' | 'stop' | 'yield'. ``at``: path -> s."""
    id: int
    kind: str
    at: dict
    group: int = 0           # light phase group


@dataclass
class LightCycle:
    """Two-group fixed-time signal: green, amber, all-red for group 0 then for group 1."""
    green: float = 14.0
    amber: float = 3.0
    all_red: float = 2.0
    offset: float = 0.0

    @property
    def period(self) -> float:
        return 2 * (self.green + self.amber + self.all_red)

    def state(self, group: int, t: float) -> str:
        half = self.green + self.amber + self.all_red
        u = (t + self.offset) % self.period - group * half
        u %= self.period
        if u < self.green:
            return "green"
        if u < self.green + self.amber:
            return "amber"
        return "red"

    def time_to_green(self, group: int, t: float) -> float:
        half = self.green + self.amber + self.all_red
        u = ((t + self.offset) % self.period - group * half) % self.period
        return 0.0 if u < self.green else self.period - u


@dataclass
class Layout:
    name: str
    segments: dict
    paths: dict = field(default_factory=dict)          # name -> Path
    path_segments: dict = field(default_factory=dict)  # name -> [(segment name, s0, s1)]
    stop_lines: list = field(default_factory=list)
    cycle: LightCycle | None = None
    dead_ends: dict = field(default_factory=dict)      # path -> s where the lane ends
    speed_limit: float = 13.9
    meta: dict = field(default_factory=dict)
    _conflicts: dict = field(default_factory=dict)     # path -> {other path: windows}
    _network: RoadNetwork | None = None

    # ---------------------------------------------------------------- building
    def add_path(self, name: str, seg_names: list[str]) -> Path:
        segs = [self.segments[n] for n in seg_names]
        p = concat([s.path for s in segs], name=name)
        self.paths[name] = p
        out, s0 = [], 0.0
        for sg in segs:
            out.append((sg.name, s0, s0 + sg.path.length))
            s0 += sg.path.length
        self.path_segments[name] = out
        return p

    @property
    def network(self) -> RoadNetwork:
        if self._network is None:
            net = RoadNetwork()
            for sg in self.segments.values():
                pts = [tuple(p) for p in sg.path.xy]
                net.add_lane(sg.start, sg.end, PolyLaneFixedWidth(
                    pts, width=sg.path.width, line_types=sg.lines, speed_limit=sg.speed_limit))
            self._network = net
        return self._network

    def segment_at(self, path: str, s: float) -> Segment:
        for name, s0, s1 in self.path_segments[path]:
            if s < s1:
                return self.segments[name]
        return self.segments[self.path_segments[path][-1][0]]

    # --------------------------------------------------------------- conflicts
    def conflicts(self, a: str, b: str) -> list[tuple]:
        """Windows ``(a_in, a_out, b_in, b_out, prio_a, prio_b)`` where paths a and b cross or merge.

        Shared segments are following, not conflict; segments that leave the same node diverge
        and only conflict away from their common start.
        """
        by_b = self.conflicts_from(a)
        if b not in by_b:
            by_b[b] = self._compute_conflicts(a, b)
        return by_b[b]

    def conflicts_from(self, a: str) -> dict:
        """The windows of path ``a`` computed so far, by other path (``conflicts`` fills it): a
        hot loop over many other paths reads this dict, not a call per pair."""
        return self._conflicts.setdefault(a, {})

    def _compute_conflicts(self, a: str, b: str, radius: float = 3.4) -> list[tuple]:
        out = []
        segs_b = {n: (s0, s1) for n, s0, s1 in self.path_segments[b]}
        for na, a0, a1 in self.path_segments[a]:
            sa = self.segments[na]
            for nb, (b0, b1) in segs_b.items():
                if nb == na:
                    continue
                sb = self.segments[nb]
                pa, pb = sa.path, sb.path
                if box_gap(pa.bbox, pb.bbox) > radius + 1e-6:
                    continue           # boxes this far apart: every pair of samples is, so d.min() > radius
                d = np.linalg.norm(pa.xy[:, None] - pb.xy[None], axis=-1)
                if d.min() > radius:
                    continue
                close_a = np.where(d.min(axis=1) < radius)[0]
                close_b = np.where(d.min(axis=0) < radius)[0]
                # pieces that meet at a node only touch there: chained (a then b), or diverging
                if sa.end == sb.start:
                    close_a = close_a[pa.s[close_a] < pa.length - 12.0]
                    close_b = close_b[pb.s[close_b] > 12.0]
                if sa.start == sb.end:
                    close_a = close_a[pa.s[close_a] > 12.0]
                    close_b = close_b[pb.s[close_b] < pb.length - 12.0]
                if sa.start == sb.start:
                    close_a = close_a[pa.s[close_a] > 12.0]
                    close_b = close_b[pb.s[close_b] > 12.0]
                if len(close_a) == 0 or len(close_b) == 0:
                    continue
                out.append((a0 + pa.s[close_a[0]], a0 + pa.s[close_a[-1]],
                            b0 + pb.s[close_b[0]], b0 + pb.s[close_b[-1]],
                            sa.priority, sb.priority))
        return out

    def lanes_xy(self):
        return [(sg.path, sg.lines) for sg in self.segments.values()]


def _bezier(p0, h0, p1, h1, ds: float = 1.0) -> np.ndarray:
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    k = 0.45 * np.linalg.norm(p1 - p0)
    c0 = p0 + k * np.array([np.cos(h0), np.sin(h0)])
    c1 = p1 - k * np.array([np.cos(h1), np.sin(h1)])
    n = max(8, int(np.linalg.norm(p1 - p0) * 1.6 / ds))
    t = np.linspace(0, 1, n)[:, None]
    return ((1 - t) ** 3) * p0 + 3 * ((1 - t) ** 2) * t * c0 + 3 * (1 - t) * t * t * c1 + t ** 3 * p1


def _rot(pts: np.ndarray, ang: float) -> np.ndarray:
    c, s = np.cos(ang), np.sin(ang)
    return pts @ np.array([[c, s], [-s, c]])


# ====================================================================== highways
def _centerline(length: float, curve_radius: float, curve_angle: float) -> np.ndarray:
    """Straight, then an arc of ``curve_angle`` (0 = straight road), then straight again."""
    if curve_radius <= 0 or abs(curve_angle) < 1e-3:
        return straight((0, 0), (length, 0))
    l0 = 0.35 * length
    arc_len = abs(curve_angle) * curve_radius
    sign = np.sign(curve_angle)
    c = np.array([l0, sign * curve_radius])
    a0 = -np.pi / 2 * sign
    pts_arc = arc(c, curve_radius, a0, a0 + curve_angle)
    h_end = curve_angle
    rest = max(length - l0 - arc_len, 10.0)
    end = pts_arc[-1] + rest * np.array([np.cos(h_end), np.sin(h_end)])
    return np.concatenate([straight((0, 0), (l0, 0)), pts_arc[1:], straight(pts_arc[-1], end)[1:]])


def highway(n_lanes: int = 3, length: float = 700.0, curve_radius: float = 0.0,
            curve_angle: float = 0.0, drop_at: float | None = None,
            speed_limit: float = 22.0) -> Layout:
    """``n_lanes`` lanes L0 (left) .. L{n-1} (right); ``drop_at``: the right lane ends there."""
    base = Path(_centerline(length, curve_radius, curve_angle), LANE_W)
    segs = {}
    for i in range(n_lanes):
        p = base.offset(i * LANE_W)
        lines = (C if i == 0 else S, C if i == n_lanes - 1 else N)
        if drop_at is not None and i == n_lanes - 1:
            p = p.sub(0, drop_at)
        segs[f"L{i}"] = Segment(f"L{i}", p, f"a{i}", f"b{i}", 1, lines, speed_limit)
    lay = Layout("highway", segs, speed_limit=speed_limit,
                 meta=dict(n_lanes=n_lanes, drop_at=drop_at, base=base))
    for i in range(n_lanes):
        lay.add_path(f"L{i}", [f"L{i}"])
    if drop_at is not None:
        lay.dead_ends[f"L{n_lanes - 1}"] = drop_at
        lay.meta["cones"] = [base.pose(np.array([drop_at + 1.0 + k]), np.array([(n_lanes - 1) * LANE_W]))
                             for k in range(0, 6, 2)]
    return lay


def merge(n_lanes: int = 2, length: float = 600.0, ramp_len: float = 120.0,
          acc_len: float = 110.0, merge_x: float = 200.0, speed_limit: float = 22.0) -> Layout:
    """Main lanes L0..L{n-1}; on-ramp R joins as an acceleration lane right of the last lane
    from ``merge_x`` for ``acc_len`` metres, where it ends (dead end)."""
    lay = highway(n_lanes, length, speed_limit=speed_limit)
    lay.name = "merge"
    y_acc = n_lanes * LANE_W
    p_start = np.array([merge_x - ramp_len, y_acc + 0.28 * ramp_len])
    ramp = _bezier(p_start, -np.arctan2(0.28 * ramp_len, ramp_len) * 0.0 - 0.27, (merge_x, y_acc), 0.0)
    acc = straight((merge_x, y_acc), (merge_x + acc_len, y_acc))
    lay.segments["ramp"] = Segment("ramp", Path(ramp, LANE_W), "r0", "r1", 0, (C, C), speed_limit)
    lay.segments["acc"] = Segment("acc", Path(acc, LANE_W), "r1", "r2", 0, (S, C), speed_limit)
    lay.add_path("R", ["ramp", "acc"])
    lay.dead_ends["R"] = lay.paths["R"].length
    lay.meta.update(merge_x=merge_x, acc_len=acc_len, ramp_len=ramp_len)
    end = lay.paths["R"].length
    lay.meta["cones"] = [lay.paths["R"].pose(np.array([end + 1.0 + k]), np.array([0.0])) for k in range(0, 6, 2)]
    return lay


def exit_(n_lanes: int = 3, length: float = 600.0, exit_x: float = 300.0,
          speed_limit: float = 22.0) -> Layout:
    """Lanes L0..L{n-1}; path X leaves the right lane at ``exit_x`` onto an exit road."""
    lay = highway(n_lanes, length, speed_limit=speed_limit)
    lay.name = "exit"
    r = n_lanes - 1
    right = lay.segments[f"L{r}"].path
    a, b = right.sub(0, exit_x), right.sub(exit_x, right.length)
    lay.segments[f"L{r}a"] = Segment(f"L{r}a", a, f"a{r}", "fork", 1, (S, C), speed_limit)
    lay.segments[f"L{r}b"] = Segment(f"L{r}b", b, "fork", f"b{r}", 1, (N, C), speed_limit)
    del lay.segments[f"L{r}"]
    y = r * LANE_W
    ex = np.concatenate([_bezier((exit_x, y), 0.0, (exit_x + 90, y + 22), 0.45),
                         straight((exit_x + 90, y + 22), (exit_x + 90 + 140 * np.cos(0.45), y + 22 + 140 * np.sin(0.45)))[1:]])
    lay.segments["exit"] = Segment("exit", Path(ex, LANE_W), "fork", "x1", 1, (C, C), 16.0)
    lay.paths.pop(f"L{r}")
    lay.path_segments.pop(f"L{r}")
    lay.add_path(f"L{r}", [f"L{r}a", f"L{r}b"])
    lay.add_path("X", [f"L{r}a", "exit"])
    lay.meta.update(exit_x=exit_x)
    return lay


# ===================================================================== junctions
ARM_NAMES = ["W", "N", "E", "S"]   # junction arm k: vehicles coming from it drive in direction k*90deg
RB_ARMS = ["E", "S", "W", "N"]     # roundabout arm k lies at angle k*90deg (screen axes, y down)


def _junction(kind: str, arm_len: float = 160.0, half: float = 12.0,
              speed_limit: float = 12.0, cycle: LightCycle | None = None,
              minor_kind: str = "stop") -> Layout:
    segs: dict = {}
    h = LANE_W / 2
    for k in range(4):
        ang = k * np.pi / 2
        inb = _rot(straight((-arm_len, h), (-half, h)), ang)
        out = _rot(straight((half, h), (arm_len, h)), ang)   # leaving in direction k
        minor = kind == "priority" and k in (1, 3)
        segs[f"in{k}"] = Segment(f"in{k}", Path(inb, LANE_W), f"o{k}", f"j{k}", 0 if minor else 2,
                                 (C, C), speed_limit)
        segs[f"out{k}"] = Segment(f"out{k}", Path(out, LANE_W), f"x{k}", f"f{k}", 2, (C, C), speed_limit)
    turns = {"S": 0, "L": 3, "R": 1}
    for k in range(4):
        hk = k * np.pi / 2
        p0 = segs[f"in{k}"].path.xy[-1]
        for t, dk in turns.items():
            j = (k + dk) % 4
            p1 = segs[f"out{j}"].path.xy[0]
            pts = straight(p0, p1) if t == "S" else _bezier(p0, hk, p1, j * np.pi / 2)
            minor = kind == "priority" and k in (1, 3)
            prio = 0 if minor else (1 if t == "L" else 2)
            segs[f"c{k}{t}"] = Segment(f"c{k}{t}", Path(pts, LANE_W), f"j{k}", f"x{j}", prio, (N, N), speed_limit)
    lay = Layout(kind, segs, speed_limit=speed_limit, cycle=cycle)
    for k in range(4):
        for t, dk in turns.items():
            j = (k + dk) % 4
            lay.add_path(f"{ARM_NAMES[k]}{t}", [f"in{k}", f"c{k}{t}", f"out{j}"])
    for k in range(4):
        at = {f"{ARM_NAMES[k]}{t}": segs[f"in{k}"].path.length - 0.5 for t in turns}
        if kind == "signalized":
            lay.stop_lines.append(StopLine(k, "light", at, group=k % 2))
        elif k in (1, 3):
            lay.stop_lines.append(StopLine(k, minor_kind, at))
    lay.meta.update(arm_len=arm_len, half=half)
    # the junction box on every path: (entry s, exit s); vehicles reserve it before entering
    lay.meta["junction"] = {name: (segs[0][2], segs[1][2]) for name, segs in lay.path_segments.items()}
    return lay


def signalized(cycle: LightCycle | None = None, **kw) -> Layout:
    return _junction("signalized", cycle=cycle or LightCycle(), **kw)


def priority(minor_kind: str = "stop", **kw) -> Layout:
    return _junction("priority", minor_kind=minor_kind, **kw)


def roundabout(radius: float = 22.0, arm_len: float = 150.0, delta: float = 0.42,
               speed_limit: float = 11.0) -> Layout:
    """Single-lane ring, traffic turning with decreasing angle; arm k at angle k*90deg."""
    segs: dict = {}
    h = LANE_W / 2
    ring_speed = 8.5
    nodes = []
    for k in range(4):
        th = k * np.pi / 2
        u = np.array([np.cos(th), np.sin(th)])
        r_in, r_out = np.array([np.sin(th), -np.cos(th)]), np.array([-np.sin(th), np.cos(th)])
        far, near = arm_len, radius + 16.0
        inb = straight(u * far + r_in * h, u * near + r_in * h)
        out = straight(u * near + r_out * h, u * far + r_out * h)
        segs[f"in{k}"] = Segment(f"in{k}", Path(inb, LANE_W), f"o{k}", f"n{k}", 0, (C, C), speed_limit)
        segs[f"out{k}"] = Segment(f"out{k}", Path(out, LANE_W), f"m{k}", f"f{k}", 2, (C, C), speed_limit)
        e_ang, x_ang = th - delta, th + delta
        pe = radius * np.array([np.cos(e_ang), np.sin(e_ang)])
        px = radius * np.array([np.cos(x_ang), np.sin(x_ang)])
        he = e_ang - np.pi / 2        # travel direction on the ring at the entry point
        hx = x_ang - np.pi / 2
        segs[f"ein{k}"] = Segment(f"ein{k}", Path(_bezier(inb[-1], th + np.pi, pe, he), LANE_W),
                                  f"n{k}", f"E{k}", 0, (N, N), ring_speed)
        segs[f"eout{k}"] = Segment(f"eout{k}", Path(_bezier(px, hx, out[0], th), LANE_W),
                                   f"X{k}", f"m{k}", 2, (N, N), ring_speed)
        nodes.append((e_ang, x_ang))
    for k in range(4):
        e_ang, x_ang = nodes[k]
        # exit node k -> entry node k (same arm), entry node k -> exit node k-1
        segs[f"rxe{k}"] = Segment(f"rxe{k}", Path(arc((0, 0), radius, x_ang, e_ang), LANE_W),
                                  f"X{k}", f"E{k}", 2, (C, S), ring_speed)
        nx = nodes[(k - 1) % 4][1] - (2 * np.pi if k == 0 else 0.0)
        segs[f"rex{k}"] = Segment(f"rex{k}", Path(arc((0, 0), radius, e_ang, nx), LANE_W),
                                  f"E{k}", f"X{(k - 1) % 4}", 2, (C, S), ring_speed)
    lay = Layout("roundabout", segs, speed_limit=speed_limit)
    for k in range(4):
        for m in (1, 2, 3):
            chain = [f"in{k}", f"ein{k}"]
            j = k
            for step in range(m):
                chain.append(f"rex{j}")
                j = (j - 1) % 4
                if step < m - 1:
                    chain.append(f"rxe{j}")
            chain += [f"eout{j}", f"out{j}"]
            lay.add_path(f"{RB_ARMS[k]}{m}", chain)
        lay.stop_lines.append(StopLine(k, "yield", {f"{RB_ARMS[k]}{m}": segs[f"in{k}"].path.length - 0.5
                                                     for m in (1, 2, 3)}))
    lay.meta.update(radius=radius, arm_len=arm_len)
    return lay


BUILDERS = {"highway": highway, "merge": merge, "exit": exit_, "signalized": signalized,
            "priority": priority, "roundabout": roundabout}


def build(name: str, **params) -> Layout:
    if name not in BUILDERS:
        raise KeyError(f"unknown layout {name!r}; choose one of {sorted(BUILDERS)}")
    if name == "signalized" and isinstance(params.get("cycle"), dict):
        params = dict(params, cycle=LightCycle(**params["cycle"]))
    return BUILDERS[name](**params)
