"""Background traffic: vehicles that follow a fixed path with IDM, obey lights and signs,
and yield at conflict zones, so that traffic does not crash into itself.

Everything a background vehicle decides is computed by :class:`TrafficManager` once per tick
from the current state; the vehicles themselves are highway-env ``Vehicle`` objects (their
kinematic bicycle model, polygons and rendering are highway-env's).
"""
from __future__ import annotations

import math

import numpy as np
from highway_env.vehicle.kinematics import Vehicle

from drif.sim.geometry import Path, curvature_speed

LAT_OVERLAP = 2.3        # |lateral offset| below which a vehicle blocks another's path [m]
LOOK_AHEAD = 90.0        # leaders further than this along the path are ignored [m]


def clip(x: float, lo: float, hi: float) -> float:
    """``float(np.clip(x, lo, hi))`` for one number and finite bounds, without numpy's call
    overhead (the same result, signed zeros and a NaN ``x`` included; ``tests/test_sim.py``
    checks the edge cases)."""
    x = float(x)
    if x != x:
        return x
    x = float(lo) if x < lo else x
    return float(hi) if x > hi else x


def idm_accel(v, v0, gaps, v_leads, a_max=2.0, b=3.0, T=1.3, s0=2.5, delta=4.0) -> list:
    """Intelligent Driver Model acceleration (Treiber et al. 2000) for each of a few leaders
    (``gaps`` may hold inf: no leader). Python floats, one operation per element: the lists are a
    handful long, where numpy's per-call overhead would be most of the cost. It gives the values
    of the numpy formula bit for bit (``tests/test_sim.py`` compares the two)."""
    v0 = 0.1 if v0 < 0.1 else v0                  # np.maximum's, NaN kept
    free = a_max * (1.0 - ((0.0 if v < 0.0 else v) / v0) ** delta)
    root = 2.0 * math.sqrt(a_max * b)
    out = []
    for gap, vl in zip(gaps, v_leads):
        if not math.isfinite(gap):                 # no leader there: no interaction term
            out.append(free)
            continue
        x = v * T + v * (v - vl) / root
        q = (s0 + (0.0 if x <= 0.0 else x)) / (gap if gap > 0.1 else 0.1)   # np.maximum's, NaN kept
        out.append(free - a_max * (q * q))
    return out


class Actor(Vehicle):
    """A background vehicle bound to one path of the layout."""

    def __init__(self, road, path: Path, path_name: str, s: float, speed: float, uid: int,
                 v0: float | None = None, length: float = 5.0, width: float = 2.0, kind: str = "car",
                 **flags):
        xy, h = path.at(np.array([s]))
        self.LENGTH, self.WIDTH = length, width
        super().__init__(road, xy[0], float(h[0]), speed)
        self.diagonal = float(np.hypot(length, width))
        self.path, self.path_name, self.s, self.uid, self.kind = path, path_name, float(s), uid, kind
        self.v0 = v0
        self.flags = dict(ignore_lights=False, ignore_conflicts=False, ignore_ego=False, parked=False,
                          emergency=False, a_max=2.0, b=3.0, T=1.3, a_lat=2.5)
        self.flags.update(flags)
        self.forced_accel: float | None = None      # scripted override (hard braking)
        self.reserved = False                        # holds the junction box
        self.stopped_at: set = set()                 # stop signs already obeyed
        self.leader_uid: int | None = None
        self.leader_gap = np.inf
        self._vcurve = curvature_speed(path, self.flags["a_lat"])
        self.color = (255, 60, 60) if self.flags["emergency"] else None
        if kind == "truck":
            self.color = (120, 120, 160)

    def set_path(self, path: Path, path_name: str | None = None, curve_limit: bool = True):
        """Switch to another path (a scripted lane change); ``curve_limit=False`` keeps the speed."""
        self.path = path
        self.path_name = path_name or self.path_name
        self._vcurve = curvature_speed(path, self.flags["a_lat"]) if curve_limit else np.full(len(path.s), 40.0)
        self.s = float(path.project(self.position[None])[0][0])

    def act(self, action=None):       # decisions come from the TrafficManager
        pass

    def on_state_update(self) -> None:   # no global closest-lane search: we know our path
        if self.road and self.road.record_history:
            self.history.appendleft(self.create_from(self))

    def step(self, dt: float) -> None:
        if self.flags["parked"]:
            self.speed = 0.0
            return
        super().step(dt)
        if self.speed < 0:
            self.speed = 0.0
        self.s = float(self.path.project_window(self.position[None], self.s - 5.0, self.s + 15.0)[0][0])

    def curve_speed(self, horizon: float) -> float:
        i0 = self.path.s.searchsorted(self.s)
        i1 = self.path.s.searchsorted(self.s + horizon)
        seg = self._vcurve[i0:max(i1, i0 + 1)]
        return float(seg.min()) if len(seg) else 40.0

    @property
    def finished(self) -> bool:
        return self.s > self.path.length - 2.0


class TrafficManager:
    """Computes every background vehicle's control each tick."""

    def __init__(self, layout, dt: float = 0.1):
        self.layout, self.dt = layout, dt
        self.actors: list[Actor] = []
        self.stops_by_path: dict[str, list] = {}
        for sl in layout.stop_lines:
            for p, s in sl.at.items():
                self.stops_by_path.setdefault(p, []).append((s, sl))

    # ------------------------------------------------------------------ helpers
    def light_state(self, sl, t: float) -> str:
        if sl.kind != "light" or self.layout.cycle is None:
            return "green"
        return self.layout.cycle.state(sl.group, t)

    def decide(self, t: float, ego, ego_path_name: str | None, ego_s: float | None) -> None:
        if all(a.flags["parked"] for a in self.actors):
            return
        everyone = list(self.actors) + ([ego] if ego is not None else [])
        pos = np.array([v.position for v in everyone])
        spd = np.array([v.speed for v in everyone])
        hdg = np.array([v.heading for v in everyone])
        lens = np.array([v.LENGTH for v in everyone])
        # once per tick, not per actor (elementwise, so the same values as per actor): who is
        # within LOOK_AHEAD of whom, and the centre and both ends of each vehicle (a car crossing
        # at an angle blocks a corridor with its nose before its centre is in it)
        dp = pos[None, :, :] - pos[:, None, :]              # dp[i, j] = pos[j] - pos[i]
        close = np.sqrt(np.add.reduce(dp * dp, axis=2)) < LOOK_AHEAD
        np.fill_diagonal(close, False)                      # not oneself
        half = np.stack([np.cos(hdg), np.sin(hdg)], 1) * (lens[:, None] / 2 - 0.5)
        nose, tail = pos + half, pos - half
        for i, a in enumerate(self.actors):                 # everyone[i] is a
            if a.flags["parked"]:
                continue
            if a.forced_accel is not None:
                a.action = {"acceleration": a.forced_accel, "steering": self._steer(a)}
                continue
            v = a.speed
            v0 = min(a.v0, a.curve_speed(max(15.0, 2.5 * v)))
            gaps, vleads, uids = [np.inf], [0.0], [None]
            # --- leaders: anything in my corridor ahead
            near = np.flatnonzero(close[i])
            if len(near):
                pts = np.concatenate([pos[near], nose[near], tail[near]])
                s_all, lat_all = a.path.project_window(pts, a.s - 10, a.s + LOOK_AHEAD)
                s_all, lat_all = s_all.tolist(), lat_all.tolist()   # Python floats: the same values
                m = len(near)
                for k, j in enumerate(near.tolist()):
                    o = everyone[j]
                    w_c = (a.WIDTH + o.WIDTH) / 2 + 0.3
                    w_e = a.WIDTH / 2 + 1.0
                    cand = [s_all[k]] if abs(lat_all[k]) < w_c else []
                    cand += [s_all[k + e * m] for e in (1, 2) if abs(lat_all[k + e * m]) < w_e]
                    cand = [c for c in cand if c - a.s > 0]
                    if not cand:
                        continue
                    s_hit = min(cand)
                    gap = (s_hit - a.s) - a.LENGTH / 2 - (o.LENGTH / 2 if abs(lat_all[k]) < w_c and s_hit == s_all[k] else 0.5)
                    if gap > LOOK_AHEAD:
                        continue
                    vl = spd[j] * np.cos(hdg[j] - a.path.heading_at_scalar(s_hit))
                    gaps.append(gap)
                    vleads.append(max(vl, 0.0))
                    uids.append(getattr(o, "uid", -1))
            # --- stop lines
            front = a.s + a.LENGTH / 2
            light_stop = False
            for s_stop, sl in self.stops_by_path.get(a.path_name, []):
                d = s_stop - front
                if d < -0.5 or d > 80:
                    continue
                if sl.kind == "light" and not a.flags["ignore_lights"]:
                    st = self.light_state(sl, t)
                    if st == "red" or (st == "amber" and d > v * v / (2 * 3.5) + 1.0):
                        gaps.append(d), vleads.append(0.0), uids.append(None)
                        light_stop = True
                elif sl.kind == "stop" and sl.id not in a.stopped_at:
                    if d < 3.0 and v < 0.2:
                        a.stopped_at.add(sl.id)
                    else:
                        gaps.append(d + 2.0), vleads.append(0.0), uids.append(None)  # s0 = 2.5 m
            # --- junction box (four-way layouts): enter only with a reservation
            jb = self.layout.meta.get("junction")
            if jb is not None and not a.flags["ignore_conflicts"]:
                entry, exit_ = jb[a.path_name]
                if a.reserved and (a.s - a.LENGTH / 2 > exit_ or (light_stop and front < entry)):
                    a.reserved = False               # left the box, or held back by the light
                elif not a.reserved and front >= entry and a.s - a.LENGTH / 2 < exit_:
                    a.reserved = True                     # already in the box: go on
                elif not a.reserved and 0 <= entry - front < 40:
                    if self.may_enter(a, everyone, ego, ego_path_name, ego_s, t):
                        if entry - front < 4.0 and self._stop_done(a) and not light_stop:
                            a.reserved = True
                    else:
                        gaps.append(entry - front - 0.5 + 2.0), vleads.append(0.0), uids.append(None)
            # --- conflict zones (roundabouts, merges)
            elif not a.flags["ignore_conflicts"]:
                y = self._yield_gap(a, everyone, ego, ego_path_name, ego_s)
                if y is not None:
                    gaps.append(y), vleads.append(0.0), uids.append(None)
            f = a.flags
            acc = idm_accel(v, v0, gaps, vleads, f["a_max"], f["b"], f["T"])
            k = min(range(len(acc)), key=acc.__getitem__)       # the first minimum, as np.argmin
            a.leader_uid, a.leader_gap = uids[k], np.float64(gaps[k])
            a.action = {"acceleration": clip(acc[k], -9.0, f["a_max"]), "steering": self._steer(a)}

    def _stop_done(self, a) -> bool:
        for s_stop, sl in self.stops_by_path.get(a.path_name, []):
            if sl.kind == "stop" and sl.id not in a.stopped_at:
                return False
        return True

    def inside_junction(self, name: str, s: float, length: float) -> bool:
        entry, exit_ = self.layout.meta["junction"][name]
        return s + length / 2 > entry and s - length / 2 < exit_

    @staticmethod
    def travel_time(d: float, v: float, a: float = 2.0, v_max: float = 10.0) -> float:
        """Time to cover ``d`` metres from speed ``v``, accelerating at ``a`` up to ``v_max``."""
        if d <= 0:
            return 0.0
        v = min(max(v, 0.0), v_max)
        d_acc = (v_max ** 2 - v ** 2) / (2 * a)
        if d <= d_acc:
            return (-v + np.sqrt(v * v + 2 * a * d)) / a
        return (v_max - v) / a + (d - d_acc) / v_max

    def may_enter(self, a, everyone, ego, ego_path_name, ego_s, t, margin: float = 1.5) -> bool:
        return self.blocker(a, everyone, ego, ego_path_name, ego_s, t, margin) is None

    def blocker(self, a, everyone, ego, ego_path_name, ego_s, t, margin: float = 1.5):
        """Junction-box rule: no conflicting vehicle inside; yield to a conflicting vehicle with
        priority that would reach a shared conflict zone before we have cleared it (plus
        ``margin`` seconds); among equals, first come first served (ties by id)."""
        jb = self.layout.meta["junction"]
        entry, exit_ = jb[a.path_name]
        front, back = a.s + a.LENGTH / 2, a.s - a.LENGTH / 2
        t_a_in = max(entry - front, 0.0) / max(a.speed, 1.5)
        for o in everyone:
            if o is a:
                continue
            if o is ego:
                if ego_path_name is None or ego_s is None or getattr(a, "flags", {}).get("ignore_ego"):
                    continue
                o_name, o_s, o_uid = ego_path_name, ego_s, -1
                # the ego counts as inside once it is committing to the box
                o_entry0 = jb[o_name][0] if o_name in jb else 0.0
                o_in = True if (0 <= o_entry0 - (o_s + o.LENGTH / 2) < 3.0 and o.speed > 0.5) else None
            else:
                o_name, o_s, o_uid, o_in = o.path_name, o.s, o.uid, o.reserved
            if o_name not in jb:
                continue
            zones = self.layout.conflicts(a.path_name, o_name)
            if not zones:
                continue
            o_entry, _ = jb[o_name]
            o_front = o_s + o.LENGTH / 2
            if o_in is None:
                o_in = self.inside_junction(o_name, o_s, o.LENGTH)
            if o_in:
                if o_s - o.LENGTH / 2 < max(z[3] for z in zones) + 1.0:
                    return o
                continue
            if o_front > o_entry or o_entry - o_front > 80:
                continue
            if o is not ego and getattr(o, "flags", None) is not None:
                if not o.flags["ignore_lights"] and any(
                        sl.kind == "light" and self.light_state(sl, t) != "green"
                        for _, sl in self.stops_by_path.get(o_name, [])):
                    continue
            elif o is ego and any(sl.kind == "light" and self.light_state(sl, t) == "red"
                                  for _, sl in self.stops_by_path.get(o_name, [])):
                continue
            t_o_entry = (o_entry - o_front) / max(o.speed, 0.3)
            for a_in, a_out, b_in, b_out, pa, pb in zones:
                t_o_in = (b_in - o_front) / max(o.speed, 0.3)
                t_a_clear = self.travel_time(a_out - back + 1.0, a.speed) + 0.5
                if pb > pa and t_o_in < t_a_clear + margin:
                    return o
                if pb == pa and (t_o_entry < t_a_in - 0.3 or (abs(t_o_entry - t_a_in) <= 0.3 and o_uid < a.uid)):
                    if t_o_in < t_a_clear + margin:
                        return o
        return None

    def _yield_gap(self, a, everyone, ego, ego_path_name, ego_s, margin: float = 1.5) -> float | None:
        """Distance to the stop point before the first conflict zone where ``a`` must yield."""
        best = None
        paths = self.layout.paths
        if a.path_name not in paths:
            return None
        a_front, a_back = a.s + a.LENGTH / 2, a.s - a.LENGTH / 2
        zones_with = self.layout.conflicts_from(a.path_name)   # o's path -> conflicts(a's, o's), as met
        for o in everyone:
            if o is a or (o is ego and getattr(a, "flags", {}).get("ignore_ego")):
                continue
            if o is ego:
                if ego_path_name is None or ego_s is None:
                    continue
                o_name, o_s, o_uid = ego_path_name, ego_s, -1
            else:
                o_name, o_s, o_uid = o.path_name, o.s, o.uid
            zones = zones_with.get(o_name)
            if zones is None:
                if o_name not in paths:
                    continue
                zones = self.layout.conflicts(a.path_name, o_name)
            for a_in, a_out, b_in, b_out, pa, pb in zones:
                if a_back > a_in - 0.5 or a_front > a_out:   # committed or passed
                    continue
                d_a = a_in - a_front
                if d_a > 45.0:
                    continue
                o_front, o_back = o_s + o.LENGTH / 2, o_s - o.LENGTH / 2
                if o_back > b_out + 1.0:
                    continue                                  # other has cleared
                inside = o_front > b_in - 0.5
                t_a_in = d_a / max(a.speed, 1.5)
                t_a_clear = (a_out - a_back + 1.0) / max(a.speed, 2.5) + (1.5 if a.speed < 2 else 0.0)
                t_o_in = (b_in - o_front) / max(o.speed, 0.05)
                if inside:
                    must = True
                elif pb > pa:
                    must = t_o_in < t_a_clear + margin and (b_in - o_front) < 70.0
                elif pb == pa:
                    must = (t_o_in < t_a_in - 0.2) or (abs(t_o_in - t_a_in) <= 0.2 and o_uid < a.uid)
                    must = must and t_o_in < t_a_clear + 1.0
                else:
                    must = False
                if must:
                    gap = d_a - 1.0 + 2.0      # stop 1 m before the zone (IDM s0 adds 2.5 m)
                    best = gap if best is None else min(best, gap)
        return best

    @staticmethod
    def _steer(a: Actor) -> float:
        """Pure pursuit on the actor's path."""
        ld = max(6.0, 0.9 * a.speed)
        d = a.path.point_at(a.s + ld) - a.position
        alpha = np.arctan2(d[1], d[0]) - a.heading
        alpha = (alpha + np.pi) % (2 * np.pi) - np.pi
        delta = np.arctan2(2.0 * a.LENGTH * np.sin(alpha), ld)
        return clip(delta, -0.7, 0.7)
