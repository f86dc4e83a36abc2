"""The privileged expert, our PDM-Lite.

PDM-Closed style (Dauner et al. 2023): every tick it builds a few proposals -- IDM speed
profiles along the current lane and along each adjacent lane of the route corridor, plus a
comfortable stop and an emergency stop -- forward-simulates each for 4 s against forecasts of
every other agent (their true paths at constant speed; privileged), and scores them for
collision, progress, route consistency (lanes that do not reach the goal must be left in time),
traffic rules (lights, stop and yield lines, conflict-zone priority), safe lane-change gaps and
comfort. The best proposal becomes 8 ego-frame waypoints (0.5 s apart) and a target speed,
which the shared controller tracks, exactly as for a learned agent.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from drif.agents.base import Agent
from drif.sim.geometry import curvature_speed
from drif.sim.traffic import clip, idm_accel

H, DT_R = 4.0, 0.2
T_R = np.arange(1, int(H / DT_R) + 1) * DT_R      # rollout times


@dataclass
class ExpertConfig:
    a_max: float = 2.5
    b: float = 3.5
    T: float = 1.4
    s0: float = 3.0
    a_lat: float = 2.2
    lane_change_time: float = 3.0
    lane_change_cost: float = 6.0
    min_follower_decel: float = -3.0
    margin: float = 0.4


def _circles(xy, heading, length, width):
    """Cover an oriented box with circles: centres (..., k, 2) and radius."""
    k = max(2, int(np.ceil(length / width)))
    offs = (np.arange(k) - (k - 1) / 2) * (length - width) / max(k - 1, 1)
    f = np.stack([np.cos(heading), np.sin(heading)], -1)
    c = xy[..., None, :] + f[..., None, :] * offs[:, None]
    r = np.hypot(width / 2, (length - width) / max(k - 1, 1) / 2)
    return c, r


class Expert(Agent):
    name, privileged = "expert", True

    def __init__(self, cfg: ExpertConfig | None = None):
        self.cfg = cfg or ExpertConfig()

    def reset(self, route):
        self.target = None          # lane (path name) we are driving to
        self.lc_since = -1e9
        self._vcurve = {}
        self.stopped_at: set = set()
        self.entered = False

    # ------------------------------------------------------------------ utils
    def _vmax(self, env, name, s, horizon):
        if name not in self._vcurve:
            self._vcurve[name] = curvature_speed(env.layout.paths[name], self.cfg.a_lat)
        p = env.layout.paths[name]
        i0, i1 = np.searchsorted(p.s, [s, s + horizon])
        seg = self._vcurve[name][i0:max(i1, i0 + 1)]
        return float(seg.min()) if len(seg) else 30.0

    def act(self, obs, privileged=None):
        env = privileged
        cfg = self.cfg
        ego = env.vehicle
        pos, v, hd = ego.position, float(ego.speed), float(ego.heading)
        # ---- where am I in the corridor
        lanes = {}
        self._lat_all = {}
        for name, p in env.corridor.items():
            s, lat = p.project(pos[None])
            s, lat = float(s[0]), float(lat[0])
            if -3 <= s <= p.length + 5.0:
                self._lat_all[name] = lat
            dh = abs((p.heading_at(np.array([max(min(s, p.length), 0.0)]))[0] - hd + np.pi) % (2 * np.pi) - np.pi)
            if -3 <= s <= p.length - 1.0 and abs(lat) < 5.6 and dh < 1.0:
                lanes[name] = (s, lat)
        if not lanes:                                         # lost: follow the reference
            s = env.progress
            xy, _ = env.ref.at(s + max(v, 3) * np.arange(1, 9) * 0.5)
            return {"waypoints": env.to_ego(xy), "target_speed": min(v, 5.0)}
        current = min(lanes, key=lambda n: (round(abs(lanes[n][1]), 1), n not in env.goal_paths))
        if self.target in lanes and abs(lanes[self.target][1]) > 0.6:
            current_or_target = self.target                   # lane change in progress
        else:
            current_or_target = current
        # ---- others, forecast along their true paths at constant speed
        actors = env.traffic.actors
        others = []
        for a in actors:
            if np.linalg.norm(a.position - pos) > 120:
                continue
            if a.flags["parked"]:
                xy = np.repeat(a.position[None], len(T_R), 0)
                hh = np.full(len(T_R), a.heading)
            else:
                xy, hh = a.path.at(a.s + a.speed * T_R)
            others.append((a, xy, hh))
        objs = [o for o in env.road.objects if np.linalg.norm(o.position - pos) < 80]
        # ---- proposals
        props = []
        v_lim = env.layout.speed_limit
        for name, (s, lat) in lanes.items():
            p = env.layout.paths[name]
            is_change = name != current_or_target
            if is_change and abs(lat) < 1.5:
                continue
            v0 = min(v_lim, self._vmax(env, name, s, max(20.0, 3.0 * v)))
            stops = self._stop_points(env, name, s, v)
            modes = [("idm", v0)]
            if not is_change:
                modes += [("stop", -3.5), ("brake", -8.0)]
            else:
                modes += [("idm", 0.7 * v0)]
            for kind, val in modes:
                props.append(self._rollout(env, p, name, s, lat, v, kind, val, stops, is_change))
        # ---- score: safe proposals first (by score), else the latest / hardest-braking one
        best, best_key = None, None
        for pr in props:
            t_col = self._first_collision(env, pr, others, objs, ego)
            ok = t_col is None and (not pr["change"] or self._lane_change_safe(env, pr, ego))
            score = pr["progress"] - (cfg.lane_change_cost if pr["change"] else 0.0)
            score += self._route_bonus(env, pr, lanes) + self._ev_bonus(env, pr)
            if pr["kind"] != "idm":
                score -= 3.0                       # prefer the nominal profile when it is safe
            if ok:
                key = (1, 0.0, score)
            else:
                key = (0, t_col if t_col is not None else 0.0, 1.0 if pr["kind"] == "brake" else 0.0)
            if best_key is None or key > best_key:
                best, best_key = pr, key
        pr = best
        if pr["change"] and self.target != pr["lane"]:
            self.lc_since = env.t
        self.target = pr["lane"]
        wp_idx = [int(round(t / DT_R)) - 1 for t in np.arange(1, 9) * 0.5]
        wp = env.to_ego(pr["xy"][wp_idx])
        v_t = float(pr["v"][int(round(0.4 / DT_R)) - 1])
        if pr["kind"] == "brake":
            v_t = 0.0
        return {"waypoints": wp, "target_speed": v_t}

    # -------------------------------------------------------------- rollouts
    def _stop_points(self, env, name, s, v):
        """Static stopping targets on lane ``name`` ahead of arc position ``s`` (front-based)."""
        cfg = self.cfg
        pts = []
        front = s + env.vehicle.LENGTH / 2
        de = env.layout.dead_ends.get(name)
        if de is not None:
            pts.append(de - 1.0)
        limit = env.route.get("lane_limits", {}).get(name)
        if limit is not None and name not in env.goal_paths:
            pts.append(limit)                 # wait for a gap rather than miss the exit
        route_path = env.route["ego_path_for_traffic"]
        if route_path == name:
            for sl in env.route["stop_lines"]:
                s_stop = sl["s"] + env.route["ego_path_offset"]
                d = s_stop - front
                if d < -0.3 or d > 90:
                    continue
                if sl["kind"] == "light":
                    st = env.layout.cycle.state(sl["group"], env.t)
                    if st == "red" or (st == "amber" and d > v * v / (2 * 4.0) + 0.5):
                        pts.append(s_stop - 0.3)
                    elif st == "green":
                        # green now, but will it still be green when we get there?
                        ttg = self._time_left_green(env, sl["group"])
                        if d / max(v, 1.0) > ttg + 1.0 and d > v * v / (2 * 3.0):
                            pts.append(s_stop - 0.3)
                elif sl["kind"] == "stop":
                    if sl["id"] not in self.stopped_at:
                        if d < 2.5 and env.vehicle.speed < 0.05:
                            self.stopped_at.add(sl["id"])
                        else:
                            pts.append(s_stop - 0.8)
            # priority: the junction box (four-way layouts) or conflict zones (roundabouts)
            pseudo = SimpleNamespace(s=s, LENGTH=env.vehicle.LENGTH, speed=max(v, 0.0), path_name=name,
                                     uid=-1, WIDTH=env.vehicle.WIDTH)
            jb = env.layout.meta.get("junction")
            if jb is not None:
                entry, exit_ = jb[name]
                if front < entry and entry - front < 40 and not self.entered:
                    if not env.traffic.may_enter(pseudo, env.traffic.actors, None, None, None, env.t, margin=1.5):
                        pts.append(entry - 0.8)
                    elif entry - front < 2.0:
                        self.entered = True
            else:
                y = env.traffic._yield_gap(pseudo, env.traffic.actors, None, None, None, margin=3.0)
                if y is not None:
                    pts.append(front + y - 2.0)
        return pts

    @staticmethod
    def _time_left_green(env, group):
        cyc = env.layout.cycle
        t = env.t
        for k in range(0, 400):
            if cyc.state(group, t + k * 0.1) != "green":
                return k * 0.1
        return 40.0

    def _rollout(self, env, p, name, s, lat, v, kind, val, stops, is_change):
        cfg = self.cfg
        L_e = env.vehicle.LENGTH
        # leaders on this lane: project everyone
        lead_s, lead_v = [], []
        for a in env.traffic.actors:
            if abs(a.position[0] - env.vehicle.position[0]) > 150 and abs(a.position[1] - env.vehicle.position[1]) > 150:
                continue
            sa, la = p.project_window(a.position[None], s - 20, s + 120)
            if abs(la[0]) < (a.WIDTH + env.vehicle.WIDTH) / 2 + 0.5 and sa[0] > s:
                hv = p.heading_at(np.array([sa[0]]))[0]
                vl = 0.0 if a.flags["parked"] else max(0.0, a.speed * np.cos(a.heading - hv))
                lead_s.append(sa[0] - (a.LENGTH + L_e) / 2)
                lead_v.append(vl)
        for o in env.road.objects:
            sa, la = p.project_window(o.position[None], s - 5, s + 100)
            if abs(la[0]) < 1.0 + 0.5 + o.WIDTH / 2 and sa[0] > s:
                lead_s.append(sa[0] - L_e / 2 - o.LENGTH / 2)
                lead_v.append(0.0)
        lead_s, lead_v = np.array(lead_s), np.array(lead_v)
        stops = np.array([st - L_e / 2 for st in stops]) if stops else np.zeros(0)   # rear->centre offsets
        ss, vv, sv, cur = [], [], s, v
        for t in T_R:
            if kind in ("stop", "brake"):
                acc = val if cur > 0 else 0.0
            else:
                gaps, vls = [np.inf], [0.0]
                if len(lead_s):
                    ls = lead_s + lead_v * (t - DT_R)
                    ahead = ls > sv - 0.5
                    gaps += list(ls[ahead] - sv)
                    vls += list(lead_v[ahead])
                if len(stops):
                    ahead = stops > sv - 1.0
                    gaps += list(stops[ahead] - sv + cfg.s0)
                    vls += [0.0] * int(ahead.sum())
                acc = clip(min(idm_accel(cur, val, gaps, vls, cfg.a_max, cfg.b, cfg.T, cfg.s0)), -8.0, cfg.a_max)
            nv = max(0.0, cur + acc * DT_R)
            sv += 0.5 * (cur + nv) * DT_R
            cur = nv
            ss.append(sv)
            vv.append(cur)
        ss, vv = np.array(ss), np.array(vv)
        t_lat = cfg.lane_change_time if is_change else 1.2      # lane change, or converge to the centre
        u = np.clip(T_R / t_lat, 0, 1)
        lat_t = lat * (1 - u * u * (3 - 2 * u))
        xy, hh = p.pose(ss, lat_t)
        dl = np.gradient(lat_t) / np.maximum(np.gradient(ss), 0.05)
        hh = hh + np.arctan(dl)
        return dict(lane=name, kind=kind, change=is_change, s=ss, v=vv, xy=xy, h=hh,
                    progress=float(ss[-1] - s), s0=s)

    def _first_collision(self, env, pr, others, objs, ego):
        cfg = self.cfg
        ce, re_ = _circles(pr["xy"], pr["h"], ego.LENGTH, ego.WIDTH)
        for a, xy, hh in others:
            if a.flags["parked"]:
                pass
            co, ro = _circles(xy, hh, a.LENGTH, a.WIDTH)
            d = np.linalg.norm(ce[:, :, None, :] - co[:, None, :, :], axis=-1).min(axis=(1, 2))
            hit = np.where(d < re_ + ro + cfg.margin)[0]
            if len(hit) == 0:
                continue
            k = hit[0]
            # not at fault: the other comes from behind in our direction
            rel = xy[k] - pr["xy"][k]
            fwd = np.array([np.cos(pr["h"][k]), np.sin(pr["h"][k])])
            dh = abs((hh[k] - pr["h"][k] + np.pi) % (2 * np.pi) - np.pi)
            if rel @ fwd < -ego.LENGTH / 2 and dh < 0.8 and not pr["change"]:
                continue
            if rel @ fwd < -ego.LENGTH / 2 and dh < 0.8 and pr["change"] and abs(pr["xy"][k] - xy[k]).sum() > 0 and k > 10:
                continue
            return float(T_R[k])
        for o in objs:
            co, ro = _circles(o.position[None], np.array([o.heading]), max(o.LENGTH, 1.0), max(o.WIDTH, 1.0))
            d = np.linalg.norm(ce[:, :, None, :] - co[0][None, None], axis=-1).min(axis=(1, 2))
            hit = np.where(d < re_ + ro + cfg.margin)[0]
            if len(hit):
                return float(T_R[hit[0]])
        return None

    def _lane_change_safe(self, env, pr, ego):
        """MOBIL-style safety: the follower in the target lane need not brake harder than b_safe."""
        cfg = self.cfg
        p = env.layout.paths[pr["lane"]]
        s_e = pr["s0"]
        for a in env.traffic.actors:
            sa, la = p.project_window(a.position[None], s_e - 80, s_e + 60)
            if abs(la[0]) > 2.4:
                continue
            gap_back = s_e - sa[0] - (a.LENGTH + ego.LENGTH) / 2
            if sa[0] <= s_e:
                if gap_back < 2.0:
                    return False
                if idm_accel(a.speed, max(a.v0 or 1.0, 1.0), [gap_back], [ego.speed])[0] < cfg.min_follower_decel:
                    return False
            else:
                gap_f = sa[0] - s_e - (a.LENGTH + ego.LENGTH) / 2
                if gap_f < 2.0 + 0.3 * ego.speed:
                    return False
        return True

    def _route_bonus(self, env, pr, lanes):
        """Lanes that do not reach the goal must be left before they end or fork away:
        a cost per lane change still needed, growing as the usable distance runs out."""
        name = pr["lane"]
        if name in env.goal_paths:
            return 0.0
        lat = lanes[name][1]
        goals = [self._lat_all[g] for g in env.goal_paths if g in self._lat_all]
        if goals:
            n = max(1, int(round(min(abs(g - lat) for g in goals) / 3.6)))
        else:
            n = 1
        limit = env.route.get("lane_limits", {}).get(name)
        if limit is None:
            limit = env.layout.dead_ends.get(name, env.layout.paths[name].length)
        left = limit - float(pr["s"][-1])
        return -12.0 * n - 40.0 * n * float(np.clip(1.0 - left / (110.0 * n), 0.0, 1.5))

    def _ev_bonus(self, env, pr):
        """Clear the lane for an emergency vehicle approaching from behind."""
        for a in env.traffic.actors:
            if not a.flags["emergency"]:
                continue
            p = env.layout.paths[pr["lane"]]
            sa, la = p.project_window(a.position[None], pr["s0"] - 150, pr["s0"] + 10)
            behind = pr["s0"] - sa[0]
            if abs(la[0]) < 2.4 and 0 < behind < 120:
                return -60.0
        return 0.0
