"""Scenario types: what happens on a route, with explicitly sampled parameters.

Each type names its layout and its Bench2Drive-style ability tags, samples its parameters
(``sample``), places background traffic and scenario actors (``populate``) and runs its
triggers every tick (``tick``). Abilities: Merge, Overtake, EmgBrake, GiveWay, TSign.

| type | layout | abilities | what happens |
|---|---|---|---|
| OnRampMerge | merge | Merge | merge from an on-ramp acceleration lane into dense flow |
| LaneDrop | highway | Merge | the ego lane ends; merge left through traffic |
| HighwayExit | exit | Merge | cross the lanes to reach an exit |
| StoppedVehicle | highway | Overtake | a broken-down car blocks the ego lane |
| Construction | highway | Overtake | cones close the ego lane for 15-25 m |
| SlowTruck | highway | Overtake | a slow truck ahead, traffic in the adjacent lane |
| HardBrake | highway | EmgBrake | the lead brakes at 6-9 m/s^2 |
| CutIn | highway | EmgBrake | a car from the next lane cuts in close ahead |
| RedLightRunner | signalized | EmgBrake, TSign | a crossing car runs its red while the ego has green |
| EmergencyVehicle | highway | GiveWay | an emergency vehicle approaches from behind |
| MinorRoadEntry | priority | GiveWay | enter from a minor road (yield line) across priority traffic |
| RoundaboutYield | roundabout | GiveWay | enter a roundabout, yielding to the ring |
| SignalizedJunction | signalized | TSign | reach a light at red, amber or green (random phase offset) |
| StopSign | priority | TSign | a stop line that needs a full stop, then cross traffic |
"""
from __future__ import annotations

import numpy as np

from drif.sim.layouts import ARM_NAMES, LANE_W, RB_ARMS

U = lambda rng, a, b: float(rng.uniform(a, b))  # noqa: E731


class Scenario:
    name = ""
    layout = ""
    abilities: tuple = ()

    def sample(self, rng) -> dict:
        """Route spec fields: layout_params, params, ego, reference, corridor, goal_paths, ..."""
        raise NotImplementedError

    def populate(self, env, p: dict, rng) -> None:
        pass

    def tick(self, env, p: dict) -> None:
        run_sources(env)


# ------------------------------------------------------------------ helpers
def lane_traffic(env, lane: str, s_lo: float, s_hi: float, gap: tuple, speed: tuple,
                 keep_clear: tuple = (), rng=None) -> None:
    """Vehicles along ``lane`` between s_lo and s_hi with random gaps; ``keep_clear``: (s0, s1) windows."""
    rng = rng if rng is not None else env.rng
    s = s_lo + U(rng, 0, gap[1])
    while s < s_hi:
        if not any(a <= s <= b for a, b in keep_clear):
            v = U(rng, *speed)
            env.spawn(lane, s, v, v0=v + U(rng, 0.0, 1.5))
        s += U(rng, *gap)


def run_sources(env) -> None:
    """Spawn junction traffic at the start of inbound arms (Poisson, clear-space checked)."""
    for paths, rate in getattr(env, "sources", []):
        if env.rng.random() < rate * 0.1:
            name = paths[int(env.rng.integers(len(paths)))]
            p0 = env.layout.paths[name].xy[0]
            if all(np.linalg.norm(v.position - p0) > 18 for v in env.road.vehicles):
                env.spawn(name, 0.0, env.layout.speed_limit * 0.8)


def highway_spec(p_lanes: int, lane: int, s0: float, length: float, **layout) -> dict:
    names = [f"L{i}" for i in range(p_lanes)]
    return dict(layout_params=dict(n_lanes=p_lanes, **layout),
                ego=dict(path=names[lane], s0=s0),
                reference=[[names[lane], s0, s0 + length]],
                corridor=names, goal_paths=names, ego_path_for_traffic=None, ego_path_offset=0.0,
                stop_lines=[], commands=[], scenario_window=None)


def curve(rng) -> dict:
    if rng.random() < 0.5:
        return {}
    return dict(curve_radius=U(rng, 250, 500), curve_angle=float(rng.choice([-1, 1]) * U(rng, 0.3, 0.8)))


# ================================================================== Merge
class OnRampMerge(Scenario):
    name, layout, abilities = "OnRampMerge", "merge", ("Merge",)

    def sample(self, rng):
        acc = U(rng, 90, 130)
        ramp = 120.0
        lp = dict(n_lanes=2, acc_len=acc, merge_x=200.0, ramp_len=ramp)
        from drif.sim.layouts import merge
        lay = merge(**lp)
        r_len = lay.paths["R"].length
        s_sw = r_len - acc * 0.45
        x_sw = 200.0 + acc * 0.55
        return dict(layout_params=lp,
                    params=dict(gap_right=[U(rng, 16, 22), U(rng, 30, 40)], v_right=[U(rng, 12, 15), U(rng, 16, 19)],
                                gap_left=[25.0, 45.0], v_left=[17.0, 21.0]),
                    ego=dict(path="R", s0=10.0, speed0=U(rng, 10, 14)),
                    reference=[["R", 10.0, s_sw], ["L1", x_sw, x_sw + 160.0]],
                    corridor=["R", "L0", "L1"], goal_paths=["L0", "L1"],
                    ego_path_for_traffic=None, ego_path_offset=0.0, stop_lines=[],
                    commands=[], scenario_window=None)

    def populate(self, env, p, rng):
        lane_traffic(env, "L1", 20, 420, p["gap_right"], p["v_right"])
        lane_traffic(env, "L0", 20, 420, p["gap_left"], p["v_left"])


class LaneDrop(Scenario):
    name, layout, abilities = "LaneDrop", "highway", ("Merge",)

    def sample(self, rng):
        drop = U(rng, 220, 300)
        spec = highway_spec(3, 2, 20.0, drop - 60, drop_at=drop, **curve(rng))
        spec["reference"] = [["L2", 20.0, drop - 50.0], ["L1", drop - 50.0, drop + 110.0]]
        spec["goal_paths"] = ["L0", "L1"]
        spec["ego"]["speed0"] = U(rng, 13, 17)
        spec["params"] = dict(gap=[U(rng, 18, 24), U(rng, 30, 45)], v=[U(rng, 12, 15), U(rng, 16, 19)])
        return spec

    def populate(self, env, p, rng):
        lane_traffic(env, "L1", 0, 450, p["gap"], p["v"])
        lane_traffic(env, "L0", 0, 450, [25, 45], [17, 21])
        lane_traffic(env, "L2", 60, env.layout.meta["drop_at"] - 80, [60, 120], [10, 13])


class HighwayExit(Scenario):
    name, layout, abilities = "HighwayExit", "exit", ("Merge",)

    def sample(self, rng):
        ex = U(rng, 240, 320)
        return dict(layout_params=dict(n_lanes=3, exit_x=ex),
                    params=dict(gap=[U(rng, 20, 26), U(rng, 35, 50)], v=[U(rng, 13, 16), U(rng, 17, 20)]),
                    ego=dict(path="L0", s0=20.0, speed0=U(rng, 15, 19)),
                    reference=[["X", 20.0, ex + 80.0]], corridor=["L0", "L1", "L2", "X"],
                    goal_paths=["X"], ego_path_for_traffic=None, ego_path_offset=0.0, stop_lines=[],
                    commands=[], scenario_window=None,
                    lane_limits={"L0": ex - 40.0, "L1": ex - 20.0, "L2": ex})

    def populate(self, env, p, rng):
        for lane in ("L1", "L2"):
            lane_traffic(env, lane, 0, 520, p["gap"], p["v"], keep_clear=[(5, 35)])
        lane_traffic(env, "L0", 60, 520, [40, 70], [18, 21])


# ================================================================ Overtake
class StoppedVehicle(Scenario):
    name, layout, abilities = "StoppedVehicle", "highway", ("Overtake",)
    obstacle = "vehicle"

    def sample(self, rng):
        n = int(rng.choice([2, 3]))
        lane = int(rng.integers(n))
        d = U(rng, 110, 170)
        spec = highway_spec(n, lane, 20.0, d + 130.0, **curve(rng))
        spec["ego"]["speed0"] = U(rng, 12, 17)
        spec["params"] = dict(obstacle_s=20.0 + d, gap=[U(rng, 25, 35), U(rng, 45, 70)], v=[U(rng, 12, 15), U(rng, 16, 19)],
                              length=U(rng, 14, 24))
        spec["scenario_window"] = [d - 60.0, d + 12.0, 60.0]
        return spec

    def populate(self, env, p, rng):
        ego_lane = env.route["ego"]["path"]
        s_obs = p["obstacle_s"]
        if self.obstacle == "vehicle":
            env.spawn(ego_lane, s_obs, 0.0, v0=0.0, parked=True, scenario=True)
        else:
            path = env.layout.paths[ego_lane]
            from highway_env.vehicle.objects import Obstacle
            for k in np.arange(0.0, p["length"], 2.5):
                xy, h = path.at(np.array([s_obs + k]))
                ob = Obstacle(env.road, xy[0], float(h[0]))
                ob.LENGTH, ob.WIDTH = 0.8, 0.8
                ob.diagonal = 1.2
                env.road.objects.append(ob)
        for lane in env.route["corridor"]:
            if lane != ego_lane:
                lane_traffic(env, lane, 0, 500, p["gap"], p["v"], keep_clear=[(0, 45)])


class Construction(StoppedVehicle):
    name, abilities = "Construction", ("Overtake",)
    obstacle = "cones"


class SlowTruck(Scenario):
    name, layout, abilities = "SlowTruck", "highway", ("Overtake",)

    def sample(self, rng):
        spec = highway_spec(2, int(rng.integers(2)), 20.0, 360.0, **curve(rng))
        spec["ego"]["speed0"] = U(rng, 14, 17)
        spec["params"] = dict(truck_s=20.0 + U(rng, 50, 80), truck_v=U(rng, 7, 10),
                              gap=[U(rng, 35, 50), U(rng, 60, 90)], v=[U(rng, 15, 17), U(rng, 18, 21)])
        spec["scenario_window"] = [0.0, 300.0, 120.0]
        return spec

    def populate(self, env, p, rng):
        ego_lane = env.route["ego"]["path"]
        env.spawn(ego_lane, p["truck_s"], p["truck_v"], v0=p["truck_v"], length=10.0, width=2.5, kind="truck", scenario=True)
        other = [c for c in env.route["corridor"] if c != ego_lane][0]
        lane_traffic(env, other, 0, 600, p["gap"], p["v"], keep_clear=[(5, 40)])


# ================================================================ EmgBrake
class HardBrake(Scenario):
    name, layout, abilities = "HardBrake", "highway", ("EmgBrake",)

    def sample(self, rng):
        n = int(rng.choice([2, 3]))
        spec = highway_spec(n, int(rng.integers(n)), 20.0, 330.0, **curve(rng))
        v = U(rng, 14, 19)
        spec["ego"]["speed0"] = v
        spec["params"] = dict(lead_gap=U(rng, 28, 40), lead_v=v, decel=U(rng, 6, 9), t_trigger=U(rng, 4, 9),
                              hold=U(rng, 2, 4), gap=[U(rng, 20, 30), U(rng, 35, 50)])
        return spec

    def populate(self, env, p, rng):
        ego_lane = env.route["ego"]["path"]
        s0 = env.route["ego"]["s0"]
        env.lead = env.spawn(ego_lane, s0 + p["lead_gap"] + 5.0, p["lead_v"], v0=p["lead_v"], scenario=True)
        env.lead_state = "cruise"
        for lane in env.route["corridor"]:
            if lane != ego_lane:
                lane_traffic(env, lane, 0, 500, p["gap"], [p["lead_v"] - 1, p["lead_v"] + 1])

    def tick(self, env, p):
        a = env.lead
        if a not in env.traffic.actors:
            return
        if env.lead_state == "cruise" and env.t >= p["t_trigger"]:
            env.lead_state, a.forced_accel = "braking", -p["decel"]
        elif env.lead_state == "braking" and a.speed <= 0.05:
            env.lead_state, env.hold_until = "holding", env.t + p["hold"]
            a.forced_accel = 0.0
        elif env.lead_state == "holding" and env.t >= env.hold_until:
            env.lead_state, a.forced_accel = "resumed", None


class CutIn(Scenario):
    name, layout, abilities = "CutIn", "highway", ("EmgBrake",)

    def sample(self, rng):
        n = int(rng.choice([2, 3]))
        lane = int(rng.integers(n))
        side = int(rng.choice([-1, 1])) if 0 < lane < n - 1 else (1 if lane == 0 else -1)
        spec = highway_spec(n, lane, 20.0, 330.0, **curve(rng))
        v = U(rng, 14, 19)
        spec["ego"]["speed0"] = v
        spec["params"] = dict(cut_lane=lane + side, v_cut=v - U(rng, 1.0, 3.5), start_ahead=U(rng, 25, 40),
                              trigger_gap=U(rng, 6, 12), lc_time=U(rng, 1.4, 2.2), dv=U(rng, 0.5, 3.0),
                              gap=[U(rng, 25, 35), U(rng, 40, 60)])
        return spec

    def populate(self, env, p, rng):
        s0 = env.route["ego"]["s0"]
        lane = f"L{p['cut_lane']}"
        env.cutter = env.spawn(lane, s0 + p["start_ahead"], p["v_cut"] + 3.0, v0=p["v_cut"] + 3.0, scenario=True)
        env.cut_state = "wait"
        ego_lane = env.route["ego"]["path"]
        for ln in env.route["corridor"]:
            if ln != ego_lane:
                lane_traffic(env, ln, 0, 500, p["gap"], [p["v_cut"], p["v_cut"] + 2],
                             keep_clear=[(s0 - 40, s0 + p["start_ahead"] + 40)] if ln == lane else ())

    def tick(self, env, p):
        from drif.sim.geometry import Path, smoothstep_shift
        a = env.cutter
        if env.cut_state == "wait" and a in env.traffic.actors:
            ego_path = env.layout.paths[env.route["ego"]["path"]]
            s_e, _ = ego_path.project(env.vehicle.position[None])
            s_a, lat_a = ego_path.project(a.position[None])
            gap = s_a[0] - s_e[0] - a.LENGTH
            if gap <= p["trigger_gap"]:
                s1 = s_a[0] + max(a.speed, 5.0) * p["lc_time"]
                pts = smoothstep_shift(ego_path, s_a[0], s1, float(lat_a[0]), 0.0)
                a.set_path(Path(pts, ego_path.width), env.route["ego"]["path"], curve_limit=False)
                a.v0 = max(env.vehicle.speed - p["dv"], 5.0)
                env.cut_state = "cutting"


class RedLightRunner(Scenario):
    name, layout, abilities = "RedLightRunner", "signalized", ("EmgBrake", "TSign")

    def sample(self, rng):
        spec = junction_spec(rng, "signalized", arm=0, move="S")
        # the ego (group 0) meets green on arrival: its green starts when it is ~60 m out
        spec["layout_params"]["cycle"] = dict(green=20.0, amber=3.0, all_red=2.0, offset=float(50 - 6.0))
        spec["params"].update(trigger=U(rng, 28, 42), v_run=U(rng, 10, 13))
        return spec

    def populate(self, env, p, rng):
        junction_traffic(env, rng, exclude_arms=(1,))
        env.runner = None

    def tick(self, env, p):
        run_sources(env)
        if env.runner is None:
            s_stop = env.route["stop_lines"][0]["s"]
            d = s_stop - (env.progress + 2.5)
            if d <= p["trigger"]:
                v_e = max(env.vehicle.speed, 3.0)
                t_e = (d + 12.0) / v_e
                name = f"{ARM_NAMES[1]}S"
                zone = env.layout.conflicts(name, env.route["ego_path_for_traffic"])
                b_in = zone[0][0] if zone else env.layout.paths[name].length / 2
                s_r = max(5.0, b_in - p["v_run"] * t_e)
                env.runner = env.spawn(name, s_r, p["v_run"], v0=p["v_run"], ignore_lights=True,
                                       ignore_ego=True, scenario=True) or False


# ================================================================= GiveWay
class EmergencyVehicle(Scenario):
    name, layout, abilities = "EmergencyVehicle", "highway", ("GiveWay",)

    def sample(self, rng):
        n = int(rng.choice([2, 3]))
        spec = highway_spec(n, int(rng.integers(n)), 120.0, 360.0, **curve(rng))
        v = U(rng, 13, 17)
        spec["ego"]["speed0"] = v
        spec["params"] = dict(ev_behind=U(rng, 50, 90), ev_v=U(rng, 25, 29), v=v,
                              gap=[U(rng, 40, 60), U(rng, 70, 110)])
        return spec

    def populate(self, env, p, rng):
        ego_lane = env.route["ego"]["path"]
        s0 = env.route["ego"]["s0"]
        env.spawn(ego_lane, s0 - p["ev_behind"], p["ev_v"] - 4, v0=p["ev_v"], emergency=True, kind="emergency", scenario=True,
                  T=0.8, a_max=3.0)
        for lane in env.route["corridor"]:
            if lane != ego_lane:
                lane_traffic(env, lane, s0 - 20, 700, p["gap"], [p["v"] - 1, p["v"] + 2],
                             keep_clear=[(s0 - 15, s0 + 25)])


def junction_spec(rng, kind: str, arm: int, move: str, **lp) -> dict:
    from drif.sim import layouts as Ls
    names = ARM_NAMES if kind != "roundabout" else RB_ARMS
    path = f"{names[arm]}{move}"
    lay = Ls.build(kind, **lp) if kind != "signalized" else Ls.signalized()
    P = lay.paths[path]
    s0, s_end = 40.0, P.length - 15.0
    stop = [sl for sl in lay.stop_lines if path in sl.at]
    stop_lines = [dict(id=sl.id, kind=sl.kind, group=sl.group, s=sl.at[path] - s0) for sl in stop]
    in_len = lay.path_segments[path][0][2]
    conn_end = lay.path_segments[path][1][2] if kind != "roundabout" else lay.path_segments[path][-2][2]
    cmd = {"S": "straight", "L": "turn_left", "R": "turn_right", "1": "turn_right", "2": "straight", "3": "turn_left"}[move]
    return dict(layout_params=dict(lp), params={},
                ego=dict(path=path, s0=s0, speed0=U(rng, 7, 11)),
                reference=[[path, s0, s_end]], corridor=[path], goal_paths=[path],
                ego_path_for_traffic=path, ego_path_offset=s0, stop_lines=stop_lines,
                commands=[[in_len - s0 - 40.0, conn_end - s0, cmd]],
                scenario_window=[in_len - s0 - 30.0, conn_end - s0, 90.0])


def junction_traffic(env, rng, exclude_arms=(), rate=(0.06, 0.14), ego_arm_ahead=True) -> None:
    lay = env.layout
    names = RB_ARMS if lay.name == "roundabout" else ARM_NAMES
    ego_path = env.route["ego"]["path"]
    ego_arm = names.index(ego_path[0])
    env.sources = []
    for k in range(4):
        if k in exclude_arms:
            continue
        paths = [p for p in lay.paths if p[0] == names[k]]
        in_len = lay.path_segments[paths[0]][0][2]
        s = U(rng, 5, 25)
        while s < in_len - 6:
            ok = True
            if k == ego_arm:
                s0 = env.route["ego"]["s0"]
                ok = not (s0 - 30 < s < s0 + 25) and (ego_arm_ahead or s < s0)
            if ok:
                env.spawn(paths[int(rng.integers(len(paths)))], s, lay.speed_limit * U(rng, 0.5, 0.8))
            s += U(rng, 25, 60)
        if k != ego_arm:
            env.sources.append((paths, U(rng, *rate)))


class MinorRoadEntry(Scenario):
    name, layout, abilities = "MinorRoadEntry", "priority", ("GiveWay",)

    def sample(self, rng):
        spec = junction_spec(rng, "priority", arm=int(rng.choice([1, 3])), move=str(rng.choice(["S", "L", "R"])),
                             minor_kind="yield")
        spec["params"] = dict(rate=[U(rng, 0.04, 0.07), U(rng, 0.07, 0.11)])
        return spec

    def populate(self, env, p, rng):
        junction_traffic(env, rng, rate=p["rate"], ego_arm_ahead=False)
        env.sources = [(ps, r * (1.0 if ps[0][0] in "WE" else 0.2)) for ps, r in env.sources]


class RoundaboutYield(Scenario):
    name, layout, abilities = "RoundaboutYield", "roundabout", ("GiveWay",)

    def sample(self, rng):
        spec = junction_spec(rng, "roundabout", arm=int(rng.integers(4)), move=str(int(rng.integers(1, 4))))
        spec["params"] = dict(rate=[U(rng, 0.05, 0.08), U(rng, 0.08, 0.13)])
        return spec

    def populate(self, env, p, rng):
        junction_traffic(env, rng, rate=p["rate"])


# ================================================================== TSign
class SignalizedJunction(Scenario):
    name, layout, abilities = "SignalizedJunction", "signalized", ("TSign",)

    def sample(self, rng):
        spec = junction_spec(rng, "signalized", arm=int(rng.integers(4)), move=str(rng.choice(["S", "L", "R"])))
        spec["layout_params"]["cycle"] = dict(green=U(rng, 12, 18), amber=3.0, all_red=2.0, offset=U(rng, 0, 40))
        spec["params"] = dict(rate=[0.03, 0.08])
        return spec

    def populate(self, env, p, rng):
        junction_traffic(env, rng, rate=p["rate"])


class StopSign(Scenario):
    name, layout, abilities = "StopSign", "priority", ("TSign",)

    def sample(self, rng):
        spec = junction_spec(rng, "priority", arm=int(rng.choice([1, 3])), move=str(rng.choice(["S", "L", "R"])),
                             minor_kind="stop")
        spec["params"] = dict(rate=[0.03, 0.08])
        return spec

    def populate(self, env, p, rng):
        junction_traffic(env, rng, rate=p["rate"], ego_arm_ahead=False)
        env.sources = [(ps, r * (1.0 if ps[0][0] in "WE" else 0.2)) for ps, r in env.sources]


SCENARIOS = {c.name: c() for c in (OnRampMerge, LaneDrop, HighwayExit, StoppedVehicle, Construction, SlowTruck,
                                    HardBrake, CutIn, RedLightRunner, EmergencyVehicle, MinorRoadEntry,
                                    RoundaboutYield, SignalizedJunction, StopSign)}
