"""The closed-loop environment: one route of the suite, simulated in highway-env at 10 Hz.

:class:`DrifEnv` is a highway-env ``AbstractEnv`` (so rendering, the kinematic vehicle model,
polygon collisions and ``ContinuousAction`` are highway-env's) whose road, traffic and
scenario come from a route spec (:mod:`drif.sim.routes`). Each tick it runs the monitors that
Bench2Drive's criteria run in CARLA and appends raw events to the route log; scoring
(:mod:`drif.scoring`) turns the log into a record.
"""
from __future__ import annotations

import time as _time

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from highway_env.envs.common.abstract import AbstractEnv
from highway_env.road.road import Road
from highway_env.vehicle.kinematics import Vehicle
from highway_env.vehicle.objects import Obstacle

from drif.sim import layouts as L
from drif.sim.geometry import Path, concat
from drif.sim.traffic import Actor, TrafficManager

DT = 0.1
COMMANDS = ("follow_lane", "change_left", "change_right", "turn_left", "turn_right", "straight")
BLOCKED_S, DEVIATION_M, ROUTE_END_M = 60.0, 30.0, 10.0
TRAFFIC_RADIUS = 45.0   # Bench2Drive keeps its background traffic within ~30-45 m of the ego


class EgoVehicle(Vehicle):
    """The vehicle under test: highway-env kinematics, no reverse, keeps driving after a contact."""

    MIN_SPEED, MAX_SPEED = 0.0, 30.0

    def clip_actions(self) -> None:
        self.crashed = False            # contacts are scored, not frozen (as in CARLA)
        super().clip_actions()

    def on_state_update(self) -> None:
        if self.road and self.road.record_history:
            self.history.appendleft(self.create_from(self))

    def step(self, dt: float) -> None:
        super().step(dt)
        self.speed = float(np.clip(self.speed, 0.0, self.MAX_SPEED))


#: Slack added to every distance pre-check that skips a pair of vehicles [m]: far more than the
#: rounding difference between a vectorised distance and highway-env's ``np.linalg.norm`` (1e-12 m
#: at these scales), so a skipped pair is one the exact check would have rejected too.
PRECHECK_SLACK_M = 1e-3


def _pair_distances(xy: np.ndarray, other: np.ndarray) -> np.ndarray:
    """(N, K) Euclidean distances between two point sets, for conservative pre-checks only."""
    d = xy[:, None, :] - other[None, :, :]
    return np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1])


class DrifRoad(Road):
    """highway-env's ``Road`` with the same step, minus the pairs that cannot collide.

    ``Road.step`` calls ``handle_collisions`` on every pair of vehicles and every vehicle-object
    pair, and each call starts with the spherical pre-check of ``_is_colliding`` (distance above
    the half diagonals plus ``speed * dt``: no contact, nothing changes). Here that pre-check is
    done for all pairs at once, with :data:`PRECHECK_SLACK_M` of slack, and ``handle_collisions``
    runs, in highway-env's order, on the pairs that pass; the result is the same as
    ``Road.step``'s, bit for bit.

    It also notes, in ``shoves``, each pair of the step whose ``handle_collisions`` set an impact:
    highway-env's anticipatory separation, for boxes that overlap or would within ``dt`` at their
    velocities (it reads what the call wrote, and changes nothing)."""

    shoves: list = []

    def _handle(self, a, b, dt: float) -> None:
        before = (a.impact, b.impact)
        a.handle_collisions(b, dt)
        if a.impact is not before[0] or b.impact is not before[1]:
            self.shoves.append((a, b))

    def step(self, dt: float) -> None:
        for vehicle in self.vehicles:
            vehicle.step(dt)
        vs, objs = self.vehicles, self.objects
        self.shoves = []
        if not vs:
            return
        xy = np.array([v.position for v in vs], float).reshape(-1, 2)
        half = np.array([v.diagonal for v in vs], float) / 2
        reach = half + np.array([v.speed for v in vs], float) * dt + PRECHECK_SLACK_M
        near = ~(_pair_distances(xy, xy) > reach[:, None] + half[None, :])     # NaN distances stay, as there
        if objs:
            oxy = np.array([o.position for o in objs], float).reshape(-1, 2)
            ohalf = np.array([o.diagonal for o in objs], float) / 2
            near_obj = ~(_pair_distances(xy, oxy) > reach[:, None] + ohalf[None, :])
        for i, vehicle in enumerate(vs):
            for j in np.flatnonzero(near[i, i + 1:]):
                self._handle(vehicle, vs[i + 1 + j], dt)
            if objs:
                for j in np.flatnonzero(near_obj[i]):
                    self._handle(vehicle, objs[j], dt)


class DrifEnv(AbstractEnv):
    """Gymnasium environment for one route; ``config["route"]`` is the route spec dict."""

    @classmethod
    def default_config(cls) -> dict:
        cfg = super().default_config()
        cfg.update({
            "observation": {"type": "drif"},
            "action": {"type": "ContinuousAction", "acceleration_range": [-8.0, 4.0],
                       "steering_range": [-0.7, 0.7], "speed_range": [0.0, 30.0]},
            "simulation_frequency": 10, "policy_frequency": 10,
            "route": None, "screen_width": 600, "screen_height": 600, "scaling": 4.0,
            "centering_position": [0.5, 0.5], "max_vehicles": 22,
            "sensor": None,   # {"grid", "sensor", "stride", "seed"}: add the BEV sensor tensor to obs
            "contacts": "overlap",   # or "shove": also log a contact highway-env separated before overlap
        })
        return cfg

    # ---------------------------------------------------------------- spaces
    def define_spaces(self) -> None:
        from highway_env.envs.common.action import action_factory
        self.action_type = action_factory(self, self.config["action"])
        self.action_space = self.action_type.space()
        self.observation_space = spaces.Dict({
            "ego_state": spaces.Box(-np.inf, np.inf, (3,), np.float32),   # speed, accel, yaw rate
            "command": spaces.Discrete(len(COMMANDS)),
            "nav_point": spaces.Box(-np.inf, np.inf, (2,), np.float32),   # ego frame, x fwd y right
        })
        self.observation_type = None

    # ----------------------------------------------------------------- reset
    def _reset(self) -> None:
        from drif.sim.scenarios import SCENARIOS
        route = self.config["route"]
        if route is None:
            raise ValueError("DrifEnv needs config['route'] (a route spec from drif.sim.routes)")
        self.route = route
        self.rng = np.random.default_rng(route["seed"])
        self.layout = L.build(route["layout"], **route["layout_params"])
        self.road = DrifRoad(network=self.layout.network, np_random=self.np_random, record_history=False)
        self.traffic = TrafficManager(self.layout, DT)
        self.scenario = SCENARIOS[route["scenario"]]
        ego_spec = route["ego"]
        self.ref = self._reference_path(route)
        start = self.layout.paths[ego_spec["path"]]
        xy, h = start.at(np.array([ego_spec["s0"]]))
        ego = EgoVehicle(self.road, xy[0], float(h[0]), ego_spec["speed0"])
        ego.color = (50, 200, 0)
        self.road.vehicles.append(ego)
        self.vehicle = ego
        self.t = 0.0
        self._uid = 0
        self.corridor = {p: self.layout.paths[p] for p in route["corridor"]}
        self.goal_paths = list(route["goal_paths"])
        for c in self.layout.meta.get("cones", []):
            ob = Obstacle(self.road, c[0][0], float(c[1][0]))
            ob.LENGTH, ob.WIDTH = 1.0, 1.0
            self.road.objects.append(ob)
        self.scenario.populate(self, route["params"], self.rng)
        # monitors
        self.progress = 0.0
        self.events: list[dict] = []
        self.trace = {k: [] for k in ("t", "x", "y", "yaw", "speed", "traffic_speed", "progress")}
        self.odometer = 0.0
        self.outside_dist = 0.0
        self.stopped_time = 0.0
        self.ended: str | None = None
        self.bg_crashes = 0
        self._prev_front = {}
        self._stop_ok: set = set()
        self._ev_block = 0.0
        self._ev_flagged = False
        self._scn_clock: float | None = None
        self._scn_flagged = False
        self._prev_speed = ego.speed
        self._prev_heading = ego.heading
        self._wall0 = _time.time()
        self.max_ticks = int(route["tick_limit"])
        self.ticks = 0
        self._log_tick()
        self.sensor = None
        if self.config.get("sensor"):
            from drif.sensor import OnlineSensor
            s = self.config["sensor"]
            self.sensor = OnlineSensor(s["grid"], s["sensor"], s.get("stride", 2), s.get("seed", 0))
            self.sensor.reset(self)

    def _reference_path(self, route) -> Path:
        ref = route["reference"]
        pieces = []
        for name, s0, s1 in ref:
            pieces.append(self.layout.paths[name].sub(s0, s1))
        return concat(pieces, name="route")

    def spawn(self, path_name: str, s: float, speed: float, **kw) -> Actor | None:
        if len(self.traffic.actors) >= self.config["max_vehicles"]:
            return None
        self._uid += 1
        path = kw.pop("path", None) or self.layout.paths[path_name]
        a = Actor(self.road, path, path_name, s, speed, self._uid, **kw)
        if a.v0 is None:
            a.v0 = self.layout.speed_limit * float(self.rng.uniform(0.75, 0.95))
        self.road.vehicles.append(a)
        self.traffic.actors.append(a)
        return a

    def despawn(self, a: Actor) -> None:
        self.traffic.actors.remove(a)
        self.road.vehicles.remove(a)

    # ------------------------------------------------------------------ step
    def step(self, action):
        ego = self.vehicle
        self.action_type.act(action)
        self.traffic.decide(self.t, ego, self.route["ego_path_for_traffic"], self.ego_path_s())
        self.road.step(DT)
        self.t += DT
        self.time = self.t
        self.steps += 1
        self.ticks += 1
        for a in list(self.traffic.actors):
            if a.finished and not a.flags["parked"]:
                self.despawn(a)
        self.scenario.tick(self, self.route["params"])
        self._monitor()
        self._log_tick()
        terminated = self.ended is not None
        truncated = False
        obs = self.observe()
        return obs, 0.0, terminated, truncated, {"events": self.events, "ended": self.ended}

    def ego_path_s(self) -> float | None:
        """Ego position on its route path (the path background traffic reasons about)."""
        name = self.route["ego_path_for_traffic"]
        if name is None:
            return None
        off = self.route["ego_path_offset"]
        return self.progress_s + off

    @property
    def progress_s(self) -> float:
        return self.progress

    # ------------------------------------------------------------- monitors
    def _event(self, etype: str, **kw) -> None:
        ego = self.vehicle
        e = {"type": etype, "t": round(self.t, 2), "x": float(ego.position[0]), "y": float(ego.position[1])}
        e.update(kw)
        self.events.append(e)

    def _contact(self, o, k: int) -> None:
        """A collision event of the ego with ``o``, the ``k``-th static object of the road if it is one."""
        kind = "layout" if isinstance(o, Obstacle) else "vehicle"
        # vehicles carry a uid; a static object is 10,000 + its index on the road (the same in
        # every process, unlike id(o), so two cones never share an id by chance)
        aid = o.uid if hasattr(o, "uid") else 10_000 + k
        self._event("collision", kind=kind, actor_id=int(aid),
                    actor_type="static.cone" if kind == "layout" else f"vehicle.{getattr(o, 'kind', 'car')}",
                    ego_speed=float(self.vehicle.speed))

    def _monitor(self) -> None:
        ego = self.vehicle
        self.odometer += ego.speed * DT
        # progress along the reference (windowed so loops and overlaps do not jump)
        s, lat = self.ref.project_window(ego.position[None], self.progress - 15.0, self.progress + 30.0)
        s, lat = float(s[0]), float(lat[0])
        if abs(lat) < DEVIATION_M:
            self.progress = float(np.clip(max(self.progress, s), 0.0, self.ref.length))
        dev = float(np.min(np.linalg.norm(self.ref.xy - ego.position, axis=1)))
        # collisions: ego against vehicles and static objects (highway-env polygons)
        n_veh = len(self.road.vehicles)
        others = self.road.vehicles + self.road.objects
        # the same test as `np.linalg.norm(o.position - ego.position) > 12`, vectorised with slack
        # first: only the objects it keeps are checked exactly
        oxy = np.array([o.position for o in others], float).reshape(-1, 2)
        close = np.flatnonzero(~(_pair_distances(np.asarray(ego.position, float)[None], oxy)[0] > 12 + PRECHECK_SLACK_M))
        touched = set()
        for k in close:
            o = others[k]
            if o is ego or np.linalg.norm(o.position - ego.position) > 12:
                continue
            hit = ego._is_colliding(o, 0)[0]
            if hit:
                touched.add(id(o))
                self._contact(o, k - n_veh)
                if isinstance(o, Actor):
                    o.crashed = True
        if self.config["contacts"] == "shove":
            # a pair highway-env shoved apart before its boxes overlapped: a contact CARLA would see.
            # Logged only; the drive is the same as under "overlap" (highway-env marks the shoved
            # vehicle crashed itself, at its next step)
            for a, b in self.road.shoves:
                o = b if a is ego else a if b is ego else None
                if o is not None and id(o) not in touched:
                    touched.add(id(o))
                    self._contact(o, self.road.objects.index(o) if isinstance(o, Obstacle) else -1)
        acts = self.traffic.actors
        if len(acts) > 1:
            axy = np.array([a.position for a in acts], float)
            half = np.array([a.diagonal for a in acts], float) / 2
            cand = _pair_distances(axy, axy) < half[:, None] + half[None, :] + PRECHECK_SLACK_M
            for i, j in zip(*np.nonzero(np.triu(cand, 1))):      # row-major: the order of the pair loop
                a, b = acts[i], acts[j]
                if np.linalg.norm(a.position - b.position) < (a.diagonal + b.diagonal) / 2 and a._is_colliding(b, 0)[0]:
                    self.bg_crashes += 1
        # road boundary: the ego is off every lane of the layout -> layout collision
        on_any, on_route = False, False
        for name, p in self.layout.paths.items():
            ps, pl = p.project_window(ego.position[None], 0, p.length) if p.length < 60 else p.project(ego.position[None])
            if -1.0 <= ps[0] <= p.length + 1.0:
                if abs(pl[0]) <= p.width / 2 + 1.2:
                    on_any = True
                if name in self.corridor and abs(pl[0]) <= p.width / 2 + 0.5:
                    on_route = True
                    break
        if not on_any:
            self._event("collision", kind="layout", actor_id=-1, actor_type="static.road_boundary",
                        ego_speed=float(ego.speed))
        if not on_route:
            self.outside_dist += ego.speed * DT
        # stop lines on the route
        front = self.progress + ego.LENGTH / 2
        prev = self._prev_front.get("ego", front)
        for sl in self.route["stop_lines"]:
            s_stop = sl["s"]
            if sl["kind"] == "light":
                st = self.layout.cycle.state(sl["group"], self.t)
                if prev < s_stop <= front and st == "red":
                    self._event("red_light", light_id=int(sl["id"]))
            elif sl["kind"] == "stop":
                if s_stop - 4.0 <= front <= s_stop + 0.5 and ego.speed < 0.1:
                    self._stop_ok.add(sl["id"])
                if prev < s_stop <= front and sl["id"] not in self._stop_ok:
                    self._event("stop_sign", stop_id=int(sl["id"]))
        self._prev_front["ego"] = front
        # emergency vehicle stuck behind the ego
        for a in self.traffic.actors:
            if a.flags["emergency"]:
                if a.leader_uid == -1 and a.leader_gap < 30 and a.speed < 0.85 * a.v0:
                    self._ev_block += DT
                if self._ev_block > 10.0 and not self._ev_flagged:
                    self._ev_flagged = True
                    self._event("yield_emergency_vehicle")
        # scenario timeout
        sc = self.route.get("scenario_window")
        if sc:
            if self._scn_clock is None and self.progress >= sc[0]:
                self._scn_clock = self.t
            if (self._scn_clock is not None and not self._scn_flagged and self.progress < sc[1]
                    and self.t - self._scn_clock > sc[2]):
                self._scn_flagged = True
                self._event("scenario_timeout", scenario=self.route["scenario"])
        # route end conditions
        self.stopped_time = self.stopped_time + DT if ego.speed < 0.1 else 0.0
        dist_end = float(np.linalg.norm(ego.position - self.ref.xy[-1]))
        if self.progress >= 0.99 * self.ref.length and dist_end <= ROUTE_END_M:
            self.ended = "completed"
        elif dev > DEVIATION_M:
            self.ended = "route_dev"
            self._event("route_dev")
        elif self.stopped_time >= BLOCKED_S:
            self.ended = "vehicle_blocked"
            self._event("vehicle_blocked")
        elif self.ticks >= self.max_ticks:
            self.ended = "route_timeout"
            self._event("route_timeout")

    def _log_tick(self) -> None:
        from drif.scoring import traffic_speed_sample
        ego = self.vehicle
        tr = self.trace
        tr["t"].append(round(self.t, 2))
        tr["x"].append(float(ego.position[0]))
        tr["y"].append(float(ego.position[1]))
        tr["yaw"].append(float(ego.heading))
        tr["speed"].append(float(ego.speed))
        tr["progress"].append(float(self.progress))
        bg = [a for a in self.traffic.actors if not a.flags.get("scenario") and not a.flags["parked"]]
        if bg:
            oxy = np.array([a.position for a in bg])
            osp = np.array([a.speed for a in bg])
            tr["traffic_speed"].append(traffic_speed_sample(ego.position, oxy, osp, radius=TRAFFIC_RADIUS))
        else:
            tr["traffic_speed"].append(None)

    # ---------------------------------------------------------- observation
    def observe(self) -> dict:
        """What any agent may see besides its sensor: ego state, route command, navigation point."""
        ego = self.vehicle
        acc = (ego.speed - self._prev_speed) / DT
        yr = ((ego.heading - self._prev_heading + np.pi) % (2 * np.pi) - np.pi) / DT
        self._prev_speed, self._prev_heading = ego.speed, ego.heading
        nav = self.to_ego(self.ref.point_at(min(self.progress + 25.0, self.ref.length))[None])[0]
        obs = {"ego_state": np.array([ego.speed, acc, yr], np.float32),
               "command": self.command(), "nav_point": nav.astype(np.float32)}
        if getattr(self, "sensor", None) is not None:
            cmd = np.zeros(len(COMMANDS), np.float32)
            cmd[obs["command"]] = 1.0
            obs["bev"] = self.sensor(self)
            obs["ego_vec"] = np.concatenate([obs["ego_state"], cmd, obs["nav_point"]]).astype(np.float32)
        return obs

    def to_ego(self, xy) -> np.ndarray:
        ego = self.vehicle
        d = np.atleast_2d(xy) - ego.position
        c, s = np.cos(ego.heading), np.sin(ego.heading)
        return np.stack([d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c], axis=1)

    def command(self) -> int:
        for cmd in self.route["commands"]:          # [s_from, s_to, command]
            if cmd[0] <= self.progress < cmd[1]:
                return COMMANDS.index(cmd[2])
        # lane-level: is the ego on a goal path here?
        ego = self.vehicle
        s, lat = self.ref.project_window(ego.position[None], self.progress - 5, self.progress + 5)
        if lat[0] < -self.ref.width * 0.6:
            return COMMANDS.index("change_right")
        if lat[0] > self.ref.width * 0.6:
            return COMMANDS.index("change_left")
        return COMMANDS.index("follow_lane")

    def privileged(self) -> "DrifEnv":
        """Ground truth for privileged agents (the expert) and for label builders."""
        return self

    # ------------------------------------------------------------------ log
    def route_log(self, error: str | None = None) -> dict:
        if self.outside_dist > 0:
            self.events.append({"type": "outside_route_lanes", "t": round(self.t, 2),
                                "x": float(self.vehicle.position[0]), "y": float(self.vehicle.position[1]),
                                "distance": self.outside_dist,
                                "percentage": 100.0 * self.outside_dist / max(self.odometer, 1e-6)})
        r = self.route
        return {
            "index": r["index"], "route_id": r["id"], "scenario_name": r["scenario"],
            "abilities": list(r["abilities"]), "layout": r["layout"],
            "route_length": float(self.ref.length), "duration_game": round(self.t, 2),
            "duration_system": _time.time() - self._wall0,
            "progress_pct": 100.0 * self.progress / self.ref.length,
            "dist_to_end": float(np.linalg.norm(self.vehicle.position - self.ref.xy[-1])),
            "distance_driven": self.odometer, "error": error, "events": self.events,
            "trace": self.trace, "bg_crashes": self.bg_crashes,
        }

    # highway-env hooks we do not use
    def _reward(self, action) -> float:
        return 0.0

    def _is_terminated(self) -> bool:
        return self.ended is not None

    def _is_truncated(self) -> bool:
        return False

    def reset(self, *, seed=None, options=None):
        gym.Env.reset(self, seed=seed)
        if options and "config" in options:
            self.configure(options["config"])
        self.update_metadata()
        self.define_spaces()
        self.time = self.steps = 0
        self.done = False
        self._reset()
        self.define_spaces()
        self.initial_obs = self.observe()          # the first observation (the constructor resets)
        return self.initial_obs, {"events": self.events}


def _default_route(scenario: str) -> dict:
    from drif.sim.routes import make_suite
    return make_suite(0, 1, split="train", scenarios=[scenario])[0]


def make_scenario_env(scenario: str, route: dict | None = None, **kw) -> DrifEnv:
    """``gym.make("drif/<Scenario>-v0")``: a training route of that type unless ``route`` is given."""
    cfg = dict(kw.pop("config", {}) or {})
    cfg["route"] = route or cfg.get("route") or _default_route(scenario)
    return DrifEnv(config=cfg, **kw)


def register() -> None:
    """Gymnasium ids: ``drif/route-v0`` (pass ``config={"route": ...}``) and ``drif/<Scenario>-v0``."""
    from drif.sim.scenarios import SCENARIOS
    if "drif/route-v0" not in gym.registry:
        gym.register(id="drif/route-v0", entry_point="drif.sim.env:DrifEnv")
    for name in SCENARIOS:
        if f"drif/{name}-v0" not in gym.registry:
            gym.register(id=f"drif/{name}-v0", entry_point="drif.sim.env:make_scenario_env",
                         kwargs={"scenario": name})
