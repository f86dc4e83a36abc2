"""Bench2Drive (v0.0.4) / CARLA leaderboard 2.0 closed-loop scoring for drif route logs.

The simulator writes one raw *route log* (a JSON-serialisable dict) per route.  This module
turns those logs into

1. per-route records in the CARLA leaderboard 2.0 checkpoint format (``score_route``),
2. aggregate metrics (``aggregate``: DS, SR, Eff, Comfort, CRoute, Coll_per_km, the five
   multi-ability success rates and MA_mean),
3. output files (``write_outputs``: ``route_records.json``, ``routes.csv``, ``metrics.json``).

Sources (all in the ``Thinklab-SJTU/Bench2Drive`` repository; re-implemented here, not copied)
--------------------------------------------------------------------------------------------
* ``leaderboard/leaderboard/utils/statistics_manager.py`` -- penalty table, infraction keys,
  status strings (``Perfect`` / ``Completed`` / ``Failed - <reason>``), score rounding
  (6 digits for scores, 3 for meta), ``num_infractions``, the global record (means, sample std,
  infractions per km with ``km = sum(route_length * score_route / 100) / 1000`` floored at
  0.001, outside-lanes km parsed from the message), entry status / eligibility, values/labels.
  Bench2Drive changed ``MIN_SPEED_INFRACTION`` to ``'unused'``: min-speed events are *recorded*
  but never penalised.
* ``leaderboard/leaderboard/scenarios/route_scenario.py`` -- which criteria a route has:
  one ``CollisionTest`` for all actor types, ``MinimumSpeedRouteTest(checkpoints=20)``,
  ``InRouteTest(offroad_max=30)``, ``ActorBlockedTest(min_speed=0.1, max_time=60)``.
* ``leaderboard/leaderboard/leaderboard_evaluator.py`` / ``scenarios/scenario_manager.py`` --
  crash handling (``"Simulation crashed"``, entry status ``Crashed``), record fields
  ``save_name`` / ``town_name`` / ``weather_id``.
* ``scenario_runner/srunner/scenariomanager/scenarioatomics/atomic_criteria.py`` -- the message
  texts, the collision filter (``CollisionTest``), the route-completion rule
  (``RouteCompletionTest``: value rounded to 2 digits, 100 once ``> 99 %`` and ``< 10 m`` from
  the end) and the efficiency checkpoints (``MinimumSpeedRouteTest``).
* ``tools/merge_reoute_json.py`` -- DS (mean ``score_composed``) and SR (status ``Completed`` or
  ``Perfect`` and no non-empty infraction list except ``min_speed_infractions``).
* ``tools/ability_benchmark.py`` -- per-ability success rate with the same success rule.
* ``tools/efficiency_smoothness_benchmark.py`` + ``leaderboard/leaderboard/autoagents/
  autonomous_agent.py::get_metric_info`` -- driving efficiency (mean of the per-route mean of the
  min-speed checkpoint percentages, values > 1000 % dropped) and driving smoothness (nuPlan-style
  comfort on 20-sample segments).

Rules as implemented (project rules win where they differ from the sources)
---------------------------------------------------------------------------
* Route completion: ``c = round(progress_pct, 2)``; ``c = 100`` if ``c > 99`` and
  ``dist_to_end < 10`` (strict, as RouteCompletionTest).  Clamped to [0, 100].
* Penalty = product over events of ``PENALTIES``; outside route lanes is one event with factor
  ``1 - pct/100`` (leaderboard: per-unit value 0, type 'increases').  No min-speed penalty.
  ``score_composed = max(completion * penalty, 0)``, rounded to 6 digits.
* Collisions (``dedup_collisions``), leaderboard ``CollisionTest`` constants
  (radius 5 m, id time 5 s, epsilon 0.1 m/s):

  - a contact while the ego speed is ``< 0.1`` m/s is ignored and not registered;
  - **project rule (default, ``mode="project"``), differs from the source**: the memory is kept
    *per actor*: a contact with actor A is ignored if the previous *registered* collision with A
    is at most 5 s old, or if the ego is still within 5 m (``<=``) of the ego location of that
    registered collision.  As in CollisionTest the 5 m memory is measured from the ego position
    at the registered collision and is forgotten as soon as the ego has been more than 5 m away
    from it at any intermediate tick (trace ticks if a trace is given, otherwise the positions of
    the intermediate raw contact events).  Contacts with *different* actors are never merged.
  - ``mode="leaderboard"`` reproduces CollisionTest literally: only the *last* registered actor
    id is remembered (for 5 s; id 0 = static is never remembered) and the 5 m location memory is
    shared by all actors (so two different actors hit at the same place count once).
* Failure events (the simulator detects them): ``vehicle_blocked`` -> ``"Failed - Agent got
  blocked"``, ``route_dev`` -> ``"Failed - Agent deviated from the route"``, ``route_timeout``
  -> ``"Failed - Agent timed out"`` with ``infractions['route_timeout'] == ['Route timeout.']``.
  (Bench2Drive's own 4000-tick cap raises ``TickRuntimeError`` -> ``"Failed - TickRuntime"`` with
  no infraction entry; the project maps its tick limit to route_timeout instead.  Neither is a
  success, DS is unaffected.)  As in the statistics manager a route whose completion reached 100
  is ``Completed``/``Perfect`` even if a failure event is present (it then is not a success
  because the failure infraction list is non-empty).
* ``error`` set -> ``"Failed - Simulation crashed"`` whatever the completion (project rule; the
  leaderboard would still write Completed if the target had been reached), the score is still
  computed from the logged events (the leaderboard also scores the criteria of a crashed route),
  the error text goes to ``record["drif"]["error"]`` and the checkpoint's entry status becomes
  ``Crashed`` (``eligible`` False).
* DS = mean ``score_composed`` over all routes (merge_route_json divides by the hard-coded 220).
  SR = 100 * successes / routes.
* Multi-ability: tag names ``Merge, Overtake, EmgBrake, GiveWay, TSign`` (Bench2Drive's
  ``Merging, Overtaking, Emergency_Brake, Give_Way, Traffic_Signs`` are accepted as aliases).
  Ability score = 100 * successes / routes carrying the tag.  **NaN if no route carries the tag;
  MA_mean is the mean over the abilities that are present** (ability_benchmark divides the sum by
  5 and would divide by zero).  ability_benchmark additionally gives every Traffic_Signs route a
  second trial that succeeds when ``score_route/100`` exceeds the junction position of the route
  and there is no stop / red-light infraction; this needs the CARLA map, so it is applied only
  when a log provides ``tsign_junction_completion`` (fraction in 0..1); otherwise TSign is the
  plain success rate.
* CRoute = 100 * routes with >= 1 de-duplicated collision / routes.
  Coll_per_km = de-duplicated collisions / max(total odometer km, 0.001) (the 0.001 floor is the
  statistics manager's).
* Eff (``traffic_speed_sample``, ``efficiency_checkpoints``, ``route_efficiency``): see those
  functions.  Surrounding traffic = *all* background vehicles alive at the tick (no radius in
  MinimumSpeedRouteTest; in CARLA the "surrounding" is only implicit: Background Activity keeps
  its vehicles in a bubble around the ego).  20 checkpoints per route, value 100 where there was
  no traffic; per-route Eff = mean of checkpoint values <= 1000; routes without checkpoints are
  skipped; Eff = mean over routes.
* Comfort (``route_comfort``): nuPlan comfort bounds of efficiency_smoothness_benchmark.py on
  20-sample segments (Savitzky-Golay window 7, order 2); per-route value = % of full segments
  within all bounds (a route of <= 20 samples is one segment: 100 or 0); Comfort = mean over
  routes, reported in % (the script prints the fraction; the paper reports %).  Faithful to
  Bench2Drive, the yaw rate is fed in **deg/s** (CARLA's ``get_angular_velocity`` unit) against
  thresholds documented as rad/s, it is phase-unwrapped with 2*pi, and the "yaw acceleration"
  is the smoothed yaw rate (no derivative; the yaw-rate bound 0.95 is the tighter one, so that
  check never changes the result).  ``route_comfort(..., yaw_rate_unit="rad")`` gives the
  physically consistent variant.
* NaN appears only where documented: ability scores without routes, MA_mean when no ability is
  present, Eff/Comfort when no route has a value, and every rate when there are no routes.
  JSON files write NaN as ``null``.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import tempfile
from functools import lru_cache
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

__all__ = [
    "ABILITIES",
    "ABILITY_ALIASES",
    "PENALTIES",
    "INFRACTION_KEYS",
    "METRIC_KEYS",
    "dedup_collisions",
    "route_completion",
    "traffic_speed_sample",
    "efficiency_checkpoints",
    "route_efficiency",
    "route_comfort",
    "efficiency_from_record",
    "is_success",
    "score_route",
    "aggregate",
    "checkpoint_json",
    "write_outputs",
]

# --------------------------------------------------------------------------------------------
# Constants
# --------------------------------------------------------------------------------------------

ABILITIES = ("Merge", "Overtake", "EmgBrake", "GiveWay", "TSign")

#: Bench2Drive's ability names (tools/ability_benchmark.py) -> ours.
ABILITY_ALIASES = {
    "Merging": "Merge",
    "Overtaking": "Overtake",
    "Emergency_Brake": "EmgBrake",
    "Give_Way": "GiveWay",
    "Traffic_Signs": "TSign",
}

#: One table of the penalty factors, keyed by leaderboard infraction key
#: (statistics_manager.PENALTY_VALUE_DICT / PENALTY_PERC_DICT).  Keys other than
#: ``outside_route_lanes`` multiply the penalty once per event.  ``outside_route_lanes`` is the
#: leaderboard's per-unit value ``v`` of an 'increases' criterion: factor
#: ``1 - (1 - v) * pct / 100`` with ``v = 0``, i.e. ``1 - pct/100``.  ``min_speed_infractions``
#: is absent on purpose: Bench2Drive marks it 'unused' (recorded, never penalised).
PENALTIES: dict[str, float] = {
    "collisions_pedestrian": 0.5,
    "collisions_vehicle": 0.6,
    "collisions_layout": 0.65,
    "red_light": 0.7,
    "stop_infraction": 0.8,
    "scenario_timeouts": 0.7,
    "yield_emergency_vehicle_infractions": 0.7,
    "outside_route_lanes": 0.0,
}

#: All leaderboard 2.0 RouteRecord infraction keys, in RouteRecord order.
INFRACTION_KEYS = (
    "collisions_layout",
    "collisions_pedestrian",
    "collisions_vehicle",
    "red_light",
    "stop_infraction",
    "outside_route_lanes",
    "min_speed_infractions",
    "yield_emergency_vehicle_infractions",
    "scenario_timeouts",
    "route_dev",
    "vehicle_blocked",
    "route_timeout",
)

#: Keys of ``aggregate``'s result, in order.
METRIC_KEYS = (
    "DS", "SR", "Eff", "Comfort", "CRoute", "Coll_per_km",
    "Merge", "Overtake", "EmgBrake", "GiveWay", "TSign", "MA_mean", "n_routes",
)

# Message templates (atomic_criteria.py / statistics_manager.py).
MSG_COLLISION = "Agent collided against object with type={type} and id={id} at (x={x}, y={y}, z={z})"
MSG_RED_LIGHT = "Agent ran a red light {id} at (x={x}, y={y}, z={z})"
MSG_STOP = "Agent ran a stop with id={id} at (x={x}, y={y}, z={z})"
MSG_OUTSIDE_LANES = ("Agent went outside its route lanes for about {distance} meters "
                     "({percentage}% of the completed route)")
MSG_MIN_SPEED = "Average speed is {value}% of the surrounding traffic's one"
MSG_YIELD_EMERGENCY = "Agent failed to yield to an emergency vehicle"
MSG_SCENARIO_TIMEOUT = "Agent timed out a scenario"
MSG_ROUTE_DEV = "Agent deviated from the route at (x={x}, y={y}, z={z})"
MSG_BLOCKED = "Agent got blocked at (x={x}, y={y}, z={z})"
MSG_ROUTE_TIMEOUT = "Route timeout."

# Status strings (statistics_manager.compute_route_statistics / FAILURE_MESSAGES).
STATUS_PERFECT = "Perfect"
STATUS_COMPLETED = "Completed"
STATUS_FAILED = "Failed"
FAIL_BLOCKED = "Agent got blocked"
FAIL_ROUTE_DEV = "Agent deviated from the route"
FAIL_TIMEOUT = "Agent timed out"
FAIL_CRASH = "Simulation crashed"

#: collision ``kind`` in the log -> leaderboard infraction key.
COLLISION_KINDS = {
    "vehicle": "collisions_vehicle",
    "pedestrian": "collisions_pedestrian",
    "layout": "collisions_layout",
}

# CollisionTest constants.
COLLISION_RADIUS = 5.0   # m
COLLISION_MAX_ID_TIME = 5.0  # s
COLLISION_EPSILON = 0.1  # m/s

# RouteCompletionTest thresholds.
COMPLETION_PERCENTAGE_THRESHOLD = 99.0  # %
COMPLETION_DISTANCE_THRESHOLD = 10.0  # m

# MinimumSpeedRouteTest.
EFFICIENCY_CHECKPOINTS = 20
EFFICIENCY_FINAL_FRACTION = 0.95  # terminate() records a last checkpoint past 95 % of the route
EFFICIENCY_MAX_VALUE = 1000.0  # efficiency_smoothness_benchmark drops checkpoint values > 1000 %

# efficiency_smoothness_benchmark.py comfort bounds (nuPlan).
COMFORT_BOUNDS = {
    "max_abs_mag_jerk": 8.37,   # m/s^3
    "max_abs_lat_accel": 4.89,  # m/s^2
    "max_lon_accel": 2.40,      # m/s^2
    "min_lon_accel": -4.05,     # m/s^2
    "max_abs_yaw_accel": 1.93,  # "rad/s^2"
    "max_abs_lon_jerk": 4.13,   # m/s^3
    "max_abs_yaw_rate": 0.95,   # "rad/s" (compared against deg/s in Bench2Drive)
}
COMFORT_SEGMENT = 20      # samples per segment (per_step)
COMFORT_WINDOW = 7        # Savitzky-Golay window
COMFORT_POLY_ORDER = 2
COMFORT_TIME_INTERVAL = 0.1  # s, Bench2Drive's hard-coded sample spacing (= our 10 Hz tick)

ROUND_DIGITS = 3
ROUND_DIGITS_SCORE = 6

_ENTRY_ELIGIBLE = {"Started": False, "Finished": True, "Rejected": False, "Crashed": False,
                   "Invalid": False}

# --------------------------------------------------------------------------------------------
# Small helpers
# --------------------------------------------------------------------------------------------


def _f(value: Any, default: float = 0.0) -> float:
    """Float conversion with a default for None / NaN."""
    if value is None:
        return default
    try:
        out = float(value)
    except (TypeError, ValueError):
        return default
    return default if math.isnan(out) else out


def _seq(value: Any) -> list:
    """A list from a list / tuple / array; [] for None."""
    return [] if value is None else list(value)


def _missing(value: Any) -> bool:
    if value is None:
        return True
    try:
        return math.isnan(float(value))
    except (TypeError, ValueError):
        return True


def _r3(value: Any) -> float:
    return round(_f(value), 3)


def _loc_kwargs(event: Mapping[str, Any]) -> dict[str, float]:
    return {"x": _r3(event.get("x")), "y": _r3(event.get("y")), "z": _r3(event.get("z"))}


def _nanmean(values: Iterable[float]) -> float:
    vals = [float(v) for v in values if v is not None and not math.isnan(float(v))]
    return float(sum(vals) / len(vals)) if vals else float("nan")


def _normalise_ability(tag: str) -> str:
    name = ABILITY_ALIASES.get(tag, tag)
    if name not in ABILITIES:
        raise ValueError(f"unknown ability tag {tag!r}; expected one of {ABILITIES}")
    return name


# --------------------------------------------------------------------------------------------
# Route completion and collisions
# --------------------------------------------------------------------------------------------


def route_completion(progress_pct: float, dist_to_end: float) -> float:
    """Route completion in % (RouteCompletionTest).

    The raw progress is rounded to 2 digits; it reads 100 once it is ``> 99`` and the ego is
    ``< 10 m`` from the route end.  The result is clamped to [0, 100].
    """
    value = round(_f(progress_pct), 2)
    dist = _f(dist_to_end, default=float("inf"))
    if value > COMPLETION_PERCENTAGE_THRESHOLD and dist < COMPLETION_DISTANCE_THRESHOLD:
        return 100.0
    return float(min(max(value, 0.0), 100.0))


def _trace_positions(trace: Mapping[str, Any] | None) -> tuple[np.ndarray, np.ndarray] | None:
    if not trace:
        return None
    t = trace.get("t")
    x = trace.get("x")
    y = trace.get("y")
    if t is None or x is None or y is None or len(t) == 0:
        return None
    tt = np.asarray(t, dtype=float)
    xy = np.column_stack([np.asarray(x, dtype=float), np.asarray(y, dtype=float)])
    return tt, xy


def dedup_collisions(events: Sequence[Mapping[str, Any]],
                     trace: Mapping[str, Any] | None = None,
                     mode: str = "project") -> list[dict]:
    """Filter raw per-tick collision contacts down to the registered collisions.

    ``events`` may contain any event types; only ``type == "collision"`` ones are considered,
    in time order.  Each contact's ``x``/``y`` is the ego position and ``ego_speed`` the ego
    speed (a missing speed counts as moving).  Returns copies of the registered contacts.

    Rules (constants of the leaderboard's CollisionTest: 5 m, 5 s, 0.1 m/s):

    * a contact while ``ego_speed < 0.1`` is ignored (and not registered);
    * ``mode="project"`` (default): per actor, a contact is ignored if the last registered
      collision with the same ``actor_id`` is ``<= 5 s`` old, or if the ego is within 5 m of the
      ego location of that registered collision and has not been farther than 5 m from it at any
      tick in between (trace ticks when ``trace`` is given, else intermediate contact events);
    * ``mode="leaderboard"``: CollisionTest literally -- one remembered actor id (5 s, id 0 never
      remembered) and one location memory shared by all actors.
    """
    if mode not in ("project", "leaderboard"):
        raise ValueError("mode must be 'project' or 'leaderboard'")
    contacts = [dict(e) for e in events if e.get("type") == "collision"]
    contacts.sort(key=lambda e: _f(e.get("t")))  # stable: keeps log order at equal times
    pos = _trace_positions(trace)

    def moved_away(loc: np.ndarray, t0: float, t1: float, idx0: int, idx1: int) -> bool:
        """Whether the ego was > 5 m from ``loc`` at some tick strictly between t0 and t1."""
        if pos is not None:
            tt, xy = pos
            sel = (tt > t0) & (tt < t1)
            if not np.any(sel):
                return False
            d = np.hypot(xy[sel, 0] - loc[0], xy[sel, 1] - loc[1])
            return bool(np.any(d > COLLISION_RADIUS))
        for k in range(idx0 + 1, idx1):
            p = np.array([_f(contacts[k].get("x")), _f(contacts[k].get("y"))])
            if math.hypot(p[0] - loc[0], p[1] - loc[1]) > COLLISION_RADIUS:
                return True
        return False

    registered: list[dict] = []
    # memory: key -> (time, location, event index); project mode keys by actor id,
    # leaderboard mode uses the keys "id" and "loc".
    mem_time: dict[Any, tuple[float, Any]] = {}
    mem_loc: dict[Any, tuple[float, np.ndarray, int]] = {}

    for i, ev in enumerate(contacts):
        t = _f(ev.get("t"))
        loc = np.array([_f(ev.get("x")), _f(ev.get("y"))])
        actor = ev.get("actor_id")
        loc_key = actor if mode == "project" else "loc"

        # Forget the location memory once the ego has been > 5 m away from it.
        if loc_key in mem_loc:
            t_reg, loc_reg, idx_reg = mem_loc[loc_key]
            if moved_away(loc_reg, t_reg, t, idx_reg, i):
                del mem_loc[loc_key]

        # Same actor within the id time window.
        if mode == "project":
            if actor in mem_time and t - mem_time[actor][0] <= COLLISION_MAX_ID_TIME:
                continue
        else:
            if "id" in mem_time:
                t_id, last_id = mem_time["id"]
                if t - t_id > COLLISION_MAX_ID_TIME:
                    del mem_time["id"]
                elif last_id == actor:
                    continue

        # Within 5 m of the remembered collision location.
        if loc_key in mem_loc:
            _, loc_reg, _ = mem_loc[loc_key]
            if math.hypot(loc[0] - loc_reg[0], loc[1] - loc_reg[1]) <= COLLISION_RADIUS:
                continue

        # The ego standing still is not at fault.
        speed = ev.get("ego_speed")
        if speed is not None and abs(_f(speed)) < COLLISION_EPSILON:
            continue

        registered.append(ev)
        mem_loc[loc_key] = (t, loc, i)
        if mode == "project":
            mem_time[actor] = (t, actor)
        elif actor is not None and actor != 0:  # id 0 = static objects, not remembered
            mem_time["id"] = (t, actor)
    return registered


# --------------------------------------------------------------------------------------------
# Efficiency
# --------------------------------------------------------------------------------------------


def traffic_speed_sample(ego_xy: Any, others_xy: Any, others_speed: Any,
                         radius: float | None = None) -> float | None:
    """Per-tick mean speed of the surrounding traffic, as MinimumSpeedRouteTest measures it.

    Bench2Drive averages ``CarlaDataProvider.get_velocity`` (speed magnitude, m/s) over *all*
    alive vehicles whose role is ``background`` -- there is no radius in the metric (the CARLA
    Background Activity itself keeps its vehicles in a bubble around the ego).  So the simulator
    should pass the background-traffic vehicles only (not scenario actors / the ego).  Returns
    ``None`` when there is no vehicle (the tick then does not count).

    ``radius`` (m, optional, default None = Bench2Drive) restricts the mean to vehicles within
    that distance of ``ego_xy``, for simulators whose traffic is not bubble-limited.
    """
    speeds = np.abs(np.asarray(others_speed, dtype=float).reshape(-1))
    if speeds.size == 0:
        return None
    if radius is not None:
        xy = np.asarray(others_xy, dtype=float).reshape(-1, 2)
        if xy.shape[0] != speeds.size:
            raise ValueError("others_xy and others_speed lengths differ")
        ego = np.asarray(ego_xy, dtype=float).reshape(2)
        near = np.hypot(xy[:, 0] - ego[0], xy[:, 1] - ego[1]) <= float(radius)
        speeds = speeds[near]
        if speeds.size == 0:
            return None
    return float(speeds.mean())


def _route_progress(trace: Mapping[str, Any], route_length: float | None,
                    progress_pct: float | None) -> np.ndarray:
    """Per-tick progress along the route in metres (monotone).

    Uses ``trace["progress"]`` (metres along the route) when the simulator logs it; otherwise the
    cumulative path length of the ego's x/y, rescaled so that it ends at the final route progress
    ``progress_pct/100 * route_length`` when both are known.
    """
    if trace.get("progress") is not None:
        prog = np.asarray([_f(p) for p in trace["progress"]], dtype=float)
    else:
        x = np.asarray(_seq(trace.get("x")), dtype=float)
        y = np.asarray(_seq(trace.get("y")), dtype=float)
        if x.size == 0:
            return np.zeros(0)
        step = np.hypot(np.diff(x), np.diff(y))
        prog = np.concatenate([[0.0], np.cumsum(step)])
        if route_length and progress_pct is not None and prog[-1] > 0:
            prog = prog * (_f(progress_pct) / 100.0 * float(route_length)) / prog[-1]
    return np.maximum.accumulate(prog) if prog.size else prog


def efficiency_checkpoints(trace: Mapping[str, Any] | None, route_length: float | None = None,
                           progress_pct: float | None = None,
                           n_checkpoints: int = EFFICIENCY_CHECKPOINTS) -> list[float]:
    """MinimumSpeedRouteTest checkpoint values (%), one per min-speed infraction message.

    The route is split into ``n_checkpoints`` (20) equal lengths.  At every tick, first, if the
    progress has advanced more than ``route_length / 20`` since the last checkpoint a checkpoint
    is closed; then, if the tick has background traffic (``traffic_speed`` not None), the ego
    speed and the traffic mean speed are accumulated.  A checkpoint's value is
    ``round(mean ego speed / mean traffic speed * 100, 2)``, or ``100`` when it has no sample
    (or the traffic sum is 0).  At the end a last checkpoint is closed if the progress is past
    95 % of the route.  ``route_length`` defaults to the final progress of the trace.
    """
    if not trace:
        return []
    speed = _seq(trace.get("speed"))
    n = len(speed)
    if n == 0:
        return []
    traffic = _seq(trace.get("traffic_speed")) if trace.get("traffic_speed") is not None else [None] * n
    if len(traffic) != n:
        raise ValueError("trace['traffic_speed'] and trace['speed'] lengths differ")
    prog = _route_progress(trace, route_length, progress_pct)
    if prog.size != n:
        raise ValueError("trace progress and trace['speed'] lengths differ")
    length = float(route_length) if route_length and route_length > 0 else float(prog[-1])
    if length <= 0:
        return []
    cp_dist = length / n_checkpoints

    values: list[float] = []
    state = {"ego": 0.0, "traffic": 0.0, "points": 0}

    def close() -> None:
        if state["points"] > 0 and state["traffic"]:
            ratio = (state["ego"] / state["points"]) / (state["traffic"] / state["points"])
            values.append(round(ratio * 100.0, 2))
        else:
            values.append(100)

    current = 0.0
    for i in range(n):
        if prog[i] - current > cp_dist:
            close()
            current = float(prog[i])
            state.update(ego=0.0, traffic=0.0, points=0)
        ts = traffic[i]
        if _missing(ts):
            continue
        state["ego"] += abs(_f(speed[i]))
        state["traffic"] += float(ts)
        state["points"] += 1
    if prog[-1] / length > EFFICIENCY_FINAL_FRACTION:
        close()
    return values


def _efficiency_from_values(values: Iterable[float]) -> float | None:
    kept = [float(v) for v in values if float(v) <= EFFICIENCY_MAX_VALUE]
    return float(sum(kept) / len(kept)) if kept else None


def route_efficiency(trace: Mapping[str, Any] | None, route_length: float | None = None,
                     progress_pct: float | None = None) -> float | None:
    """Per-route driving efficiency (%), as efficiency_smoothness_benchmark.py reads it.

    Mean of the route's checkpoint values (``efficiency_checkpoints``) that are ``<= 1000``;
    ``None`` when there is none (Bench2Drive then leaves the route out of the mean).
    """
    return _efficiency_from_values(efficiency_checkpoints(trace, route_length, progress_pct))


# --------------------------------------------------------------------------------------------
# Comfort (smoothness)
# --------------------------------------------------------------------------------------------


@lru_cache(maxsize=64)
def _savgol_matrix(n: int, window: int, order: int, deriv: int, delta: float) -> np.ndarray:
    """Linear operator equal to ``scipy.signal.savgol_filter(.., mode='interp')`` on n samples.

    Interior samples use the window centred on them; the first/last ``window // 2`` samples use
    the polynomial fitted to the first/last window, as scipy's 'interp' mode does.
    """
    half = window // 2
    mat = np.zeros((n, n))
    for i in range(n):
        start = min(max(i - half, 0), n - window)
        xs = np.arange(window, dtype=float) - (i - start)
        design = np.vander(xs, order + 1, increasing=True)
        coeffs = np.linalg.pinv(design)[deriv] * math.factorial(deriv) / (delta ** deriv)
        mat[i, start:start + window] = coeffs
    return mat


def _savgol(y: np.ndarray, window: int, order: int, deriv: int = 0, delta: float = 1.0) -> np.ndarray:
    return _savgol_matrix(len(y), window, order, deriv, float(delta)) @ y


def _phase_unwrap(values: np.ndarray) -> np.ndarray:
    """efficiency_smoothness_benchmark._phase_unwrap (applied by Bench2Drive to the yaw rate)."""
    adjust = np.zeros_like(values)
    adjust[1:] = np.cumsum(np.round(np.diff(values) / (2.0 * np.pi)))
    return values - 2.0 * np.pi * adjust


#: the six bounds of a segment, in the order ``segment_checks`` returns them
COMFORT_CHECKS = ("lon accel", "lat accel", "jerk magnitude", "lon jerk", "yaw accel", "yaw rate")


def segment_checks(acc: np.ndarray, yaw_rate: np.ndarray, fwd: np.ndarray,
                   right: np.ndarray, delta: float) -> tuple[bool, ...]:
    """compute_comfort_metric on one segment: whether it keeps each bound of ``COMFORT_CHECKS``
    (all: comfortable)."""
    window = min(COMFORT_WINDOW, len(acc))
    order = COMFORT_POLY_ORDER
    if not order < window:
        raise ValueError(f"{order} < {window} does not hold")
    yaw = _phase_unwrap(yaw_rate)
    lon = np.einsum("ij,ij->i", acc, fwd)
    lat = np.einsum("ij,ij->i", acc, right)
    mag = np.hypot(acc[:, 0], acc[:, 1])

    yaw_acc = _savgol(yaw, window, order)  # Bench2Drive: smoothed yaw rate, no derivative
    yaw = _savgol(yaw, window, order)
    lon = _savgol(lon, window, order)
    lat = _savgol(lat, window, order)
    mag = _savgol(mag, window, order)
    mag_jerk = _savgol(mag, window, order, deriv=1, delta=delta)
    lon_jerk = _savgol(lon, window, order, deriv=1, delta=delta)

    b = COMFORT_BOUNDS
    checks = (
        (lon, b["min_lon_accel"], b["max_lon_accel"]),
        (lat, -b["max_abs_lat_accel"], b["max_abs_lat_accel"]),
        (mag_jerk, -b["max_abs_mag_jerk"], b["max_abs_mag_jerk"]),
        (lon_jerk, -b["max_abs_lon_jerk"], b["max_abs_lon_jerk"]),
        (yaw_acc, -b["max_abs_yaw_accel"], b["max_abs_yaw_accel"]),
        (yaw, -b["max_abs_yaw_rate"], b["max_abs_yaw_rate"]),
    )
    return tuple(bool(np.all((sig > lo) & (sig < hi))) for sig, lo, hi in checks)


def _backward_diff(values: np.ndarray, t: np.ndarray) -> np.ndarray:
    out = np.zeros_like(values)
    if len(values) > 1:
        dt = np.diff(t)
        dt = np.where(dt > 0, dt, np.nan)
        out[1:] = np.diff(values, axis=0) / (dt[:, None] if values.ndim == 2 else dt)
        out[0] = out[1]
        out = np.nan_to_num(out)
    return out


def route_comfort(trace: Mapping[str, Any] | None, yaw_rate_unit: str = "deg") -> float | None:
    """Per-route driving smoothness (%), Bench2Drive's ``seg_compute_comfort_metric``.

    The per-tick quantities of ``get_metric_info`` are rebuilt from the trace: velocity
    ``speed * (cos yaw, sin yaw)``; acceleration = backward difference of the velocity (CARLA's
    actor acceleration), first sample copied from the second; yaw rate = backward difference of
    the unwrapped yaw, in deg/s by default (CARLA's angular-velocity unit, as Bench2Drive feeds
    it; ``yaw_rate_unit="rad"`` for rad/s); forward/right unit vectors from the yaw.

    The trace is cut into segments of 20 samples; the last partial segment is dropped.  A segment
    is comfortable when, after Savitzky-Golay smoothing (window 7, order 2), every sample of:
    longitudinal acceleration in (-4.05, 2.40) m/s^2, |lateral acceleration| < 4.89 m/s^2,
    |jerk magnitude| < 8.37 m/s^3, |longitudinal jerk| < 4.13 m/s^3, |yaw "acceleration"| < 1.93
    and |yaw rate| < 0.95 (all strict).  Returns 100 * comfortable segments / segments; a trace of
    <= 20 samples is a single segment (100 or 0).  ``None`` for fewer than 3 samples.
    The jerk derivative uses the trace's median tick as spacing (0.1 s for the 10 Hz trace,
    the value Bench2Drive hard-codes).
    """
    segments = route_comfort_segments(trace, yaw_rate_unit)
    return None if segments is None else comfort_of_segments(segments)


def comfort_of_segments(segments: list) -> float:
    """``route_comfort`` from ``route_comfort_segments``' (non-empty) result: the share of
    comfortable segments, in %."""
    return 100.0 * sum(all(s) for s in segments) / len(segments)


def route_comfort_segments(trace: Mapping[str, Any] | None, yaw_rate_unit: str = "deg") -> list | None:
    """``segment_checks`` of each segment ``route_comfort`` scores (None where it gives None)."""
    if yaw_rate_unit not in ("deg", "rad"):
        raise ValueError("yaw_rate_unit must be 'deg' or 'rad'")
    if not trace:
        return None
    speed = np.asarray([_f(v) for v in _seq(trace.get("speed"))], dtype=float)
    yaw = np.asarray([_f(v) for v in _seq(trace.get("yaw"))], dtype=float)
    n = len(speed)
    if n < COMFORT_POLY_ORDER + 1 or len(yaw) != n:
        return None
    t_raw = trace.get("t")
    if t_raw is not None and len(t_raw) == n:
        t = np.asarray(t_raw, dtype=float)
    else:
        t = np.arange(n) * COMFORT_TIME_INTERVAL
    steps = np.diff(t)
    steps = steps[steps > 0]
    delta = float(np.median(steps)) if steps.size else COMFORT_TIME_INTERVAL

    fwd = np.column_stack([np.cos(yaw), np.sin(yaw)])
    right = np.column_stack([-np.sin(yaw), np.cos(yaw)])
    vel = speed[:, None] * fwd
    acc = _backward_diff(vel, t)
    yaw_rate = _backward_diff(np.unwrap(yaw), t)
    if yaw_rate_unit == "deg":
        yaw_rate = np.degrees(yaw_rate)

    if n <= COMFORT_SEGMENT:
        return [segment_checks(acc, yaw_rate, fwd, right, delta)]
    return [segment_checks(acc[sl], yaw_rate[sl], fwd[sl], right[sl], delta)
            for sl in (slice(s, s + COMFORT_SEGMENT) for s in range(0, n - COMFORT_SEGMENT + 1, COMFORT_SEGMENT))]


# --------------------------------------------------------------------------------------------
# Per-route record
# --------------------------------------------------------------------------------------------


def is_success(record: Mapping[str, Any]) -> bool:
    """merge_route_json.py / ability_benchmark.py success rule.

    Status ``Completed`` or ``Perfect`` and every infraction list empty except
    ``min_speed_infractions``.
    """
    if record.get("status") not in (STATUS_COMPLETED, STATUS_PERFECT):
        return False
    for key, value in (record.get("infractions") or {}).items():
        if key != "min_speed_infractions" and len(value) > 0:
            return False
    return True


def score_route(log: Mapping[str, Any]) -> dict:
    """Score one route log into a leaderboard 2.0 RouteRecord (plus a ``"drif"`` sub-dict)."""
    events = list(log.get("events") or [])
    trace = log.get("trace") or {}
    route_length = _f(log.get("route_length"))
    progress_pct = _f(log.get("progress_pct"))
    infractions: dict[str, list[str]] = {key: [] for key in INFRACTION_KEYS}
    penalty = 1.0
    failure_message = ""

    # Route timeout is checked first by the statistics manager, criteria may overwrite it.
    if any(e.get("type") == "route_timeout" for e in events):
        infractions["route_timeout"].append(MSG_ROUTE_TIMEOUT)
        failure_message = FAIL_TIMEOUT

    has_trace = len(_seq(trace.get("t"))) > 0
    collisions = dedup_collisions(events, trace=trace if has_trace else None)
    n_collisions = 0
    for ev in collisions:
        key = COLLISION_KINDS.get(str(ev.get("kind")))
        if key is None:
            continue  # registered but not a vehicle / walker / static: no event (CollisionTest)
        n_collisions += 1
        penalty *= PENALTIES[key]
        infractions[key].append(MSG_COLLISION.format(
            type=ev.get("actor_type", ev.get("kind")), id=ev.get("actor_id"), **_loc_kwargs(ev)))

    for ev in events:
        kind = ev.get("type")
        if kind == "red_light":
            penalty *= PENALTIES["red_light"]
            infractions["red_light"].append(MSG_RED_LIGHT.format(id=ev.get("light_id"),
                                                                 **_loc_kwargs(ev)))
        elif kind == "stop_sign":
            penalty *= PENALTIES["stop_infraction"]
            infractions["stop_infraction"].append(MSG_STOP.format(id=ev.get("stop_id"),
                                                                  **_loc_kwargs(ev)))
        elif kind == "scenario_timeout":
            penalty *= PENALTIES["scenario_timeouts"]
            infractions["scenario_timeouts"].append(MSG_SCENARIO_TIMEOUT)
        elif kind == "yield_emergency_vehicle":
            penalty *= PENALTIES["yield_emergency_vehicle_infractions"]
            infractions["yield_emergency_vehicle_infractions"].append(MSG_YIELD_EMERGENCY)
        elif kind == "outside_route_lanes":
            pct = _f(ev.get("percentage"))
            dist = _f(ev.get("distance"))
            if pct <= 0 and dist <= 0:
                continue  # the leaderboard only creates the event once some distance is wrong
            pct = min(max(pct, 0.0), 100.0)
            penalty *= 1.0 - (1.0 - PENALTIES["outside_route_lanes"]) * pct / 100.0
            infractions["outside_route_lanes"].append(MSG_OUTSIDE_LANES.format(
                distance=round(dist, 3), percentage=round(pct, 2)))
        elif kind == "route_dev":
            failure_message = FAIL_ROUTE_DEV
            infractions["route_dev"].append(MSG_ROUTE_DEV.format(**_loc_kwargs(ev)))
        elif kind == "vehicle_blocked":
            failure_message = FAIL_BLOCKED
            infractions["vehicle_blocked"].append(MSG_BLOCKED.format(**_loc_kwargs(ev)))

    # Efficiency checkpoints -> min-speed infraction messages (recorded, never penalised).
    checkpoints = efficiency_checkpoints(trace, route_length or None, progress_pct)
    infractions["min_speed_infractions"] = [MSG_MIN_SPEED.format(value=v) for v in checkpoints]

    completion = route_completion(progress_pct, log.get("dist_to_end"))
    score_route_ = round(completion, ROUND_DIGITS_SCORE)
    score_penalty = round(penalty, ROUND_DIGITS_SCORE)
    score_composed = round(max(completion * penalty, 0.0), ROUND_DIGITS_SCORE)
    num_infractions = sum(len(v) for v in infractions.values())

    error = log.get("error")
    if error:
        status = f"{STATUS_FAILED} - {FAIL_CRASH}"
    elif completion >= 100:
        status = STATUS_COMPLETED if num_infractions > 0 else STATUS_PERFECT
    else:
        status = STATUS_FAILED + (f" - {failure_message}" if failure_message else "")

    route_num = log.get("route_id", log.get("index", 0))
    route_id = f"RouteScenario_{route_num}_rep0"
    layout = log.get("layout")
    scenario_name = log.get("scenario_name")
    abilities = [_normalise_ability(a) for a in (log.get("abilities") or [])]
    record = {
        "index": int(log.get("index", 0)),
        "route_id": route_id,
        "scenario_name": scenario_name,
        "weather_id": log.get("weather_id"),
        "save_name": f"{route_id}_{layout}_{scenario_name}",
        "town_name": layout,
        "status": status,
        "num_infractions": num_infractions,
        "infractions": infractions,
        "scores": {
            "score_route": score_route_,
            "score_penalty": score_penalty,
            "score_composed": score_composed,
        },
        "meta": {
            "route_length": round(route_length, ROUND_DIGITS),
            "duration_game": round(_f(log.get("duration_game")), ROUND_DIGITS),
            "duration_system": round(_f(log.get("duration_system")), ROUND_DIGITS),
        },
    }
    drif = {
        "abilities": abilities,
        "layout": layout,
        "success": False,
        "n_collisions": n_collisions,
        "distance_driven": _f(log.get("distance_driven")),
        "efficiency": _efficiency_from_values(checkpoints),
        "comfort": route_comfort(trace),
        "error": str(error) if error else None,
    }
    if log.get("tsign_junction_completion") is not None:
        drif["tsign_junction_completion"] = _f(log.get("tsign_junction_completion"))
    record["drif"] = drif
    drif["success"] = is_success(record)
    return record


# --------------------------------------------------------------------------------------------
# Aggregation
# --------------------------------------------------------------------------------------------


def aggregate(records: Sequence[Mapping[str, Any]]) -> dict:
    """Aggregate route records into the drif metrics (see the module docstring).

    Returns exactly ``METRIC_KEYS``: DS, SR, CRoute, the ability scores and MA_mean in %,
    Eff and Comfort in %, Coll_per_km, and ``n_routes`` (int).
    """
    n = len(records)
    nan = float("nan")
    out: dict[str, Any] = {key: nan for key in METRIC_KEYS}
    out["n_routes"] = n
    if n == 0:
        return out

    successes = [is_success(r) for r in records]
    out["DS"] = float(sum(_f(r["scores"]["score_composed"]) for r in records) / n)
    out["SR"] = 100.0 * sum(successes) / n
    out["Eff"] = _nanmean(_f((r.get("drif") or {}).get("efficiency"), nan) for r in records)
    out["Comfort"] = _nanmean(_f((r.get("drif") or {}).get("comfort"), nan) for r in records)
    n_coll = [int((r.get("drif") or {}).get("n_collisions", 0)) for r in records]
    out["CRoute"] = 100.0 * sum(1 for c in n_coll if c > 0) / n
    km = sum(_f((r.get("drif") or {}).get("distance_driven")) for r in records) / 1000.0
    out["Coll_per_km"] = float(sum(n_coll) / max(km, 0.001))

    stats = {a: [0, 0] for a in ABILITIES}
    for rec, ok in zip(records, successes):
        drif = rec.get("drif") or {}
        tags = {_normalise_ability(a) for a in (drif.get("abilities") or [])}
        for a in tags:
            stats[a][1] += 1
            stats[a][0] += int(ok)
        junction = drif.get("tsign_junction_completion")
        if "TSign" in tags and junction is not None:
            inf = rec.get("infractions") or {}
            passed = (_f(rec["scores"]["score_route"]) / 100.0 > _f(junction)
                      and not inf.get("stop_infraction") and not inf.get("red_light"))
            stats["TSign"][1] += 1
            stats["TSign"][0] += int(passed)
    for a in ABILITIES:
        ok, total = stats[a]
        out[a] = 100.0 * ok / total if total else nan
    out["MA_mean"] = _nanmean(out[a] for a in ABILITIES)
    return out


def _global_record(records: Sequence[Mapping[str, Any]]) -> dict:
    """statistics_manager.compute_global_statistics."""
    total = len(records)
    infractions = {key: 0.0 for key in INFRACTION_KEYS}
    means = {"score_composed": 0.0, "score_route": 0.0, "score_penalty": 0.0}
    meta: dict[str, Any] = {"total_length": 0.0, "duration_game": 0.0, "duration_system": 0.0,
                            "exceptions": []}
    status = STATUS_PERFECT
    for rec in records:
        for key in means:
            means[key] += _f(rec["scores"][key]) / total
        meta["total_length"] += _f(rec["meta"]["route_length"])
        meta["duration_game"] += _f(rec["meta"]["duration_game"])
        meta["duration_system"] += _f(rec["meta"]["duration_system"])
        result = STATUS_FAILED if STATUS_FAILED in rec["status"] else rec["status"]
        if result == STATUS_FAILED:
            meta["exceptions"].append([rec["route_id"], rec["index"], rec["status"]])
            status = STATUS_FAILED
        elif status == STATUS_PERFECT and result != STATUS_PERFECT:
            status = result
    means = {k: round(v, ROUND_DIGITS_SCORE) for k, v in means.items()}
    std = {k: 0.0 for k in means}
    if total > 1:
        for rec in records:
            for key in std:
                std[key] += (_f(rec["scores"][key]) - means[key]) ** 2
        std = {k: round(math.sqrt(v / (total - 1)), ROUND_DIGITS) for k, v in std.items()}

    km = 0.0
    for rec in records:
        km += _f(rec["meta"]["route_length"]) / 1000.0 * _f(rec["scores"]["score_route"]) / 100.0
        for key in INFRACTION_KEYS:
            msgs = rec["infractions"].get(key, [])
            if key == "outside_route_lanes":
                infractions[key] += float(msgs[0].split(" ")[8]) / 1000.0 if msgs else 0.0
            else:
                infractions[key] += len(msgs)
    km = max(km, 0.001)
    for key in INFRACTION_KEYS:
        if key != "outside_route_lanes":
            infractions[key] /= km
        infractions[key] = round(infractions[key], ROUND_DIGITS)
    return {
        "index": -1,
        "route_id": -1,
        "status": status,
        "infractions": infractions,
        "scores_mean": means,
        "scores_std_dev": std,
        "meta": meta,
    }


_LABELS = [
    ("Avg. driving score", "score_composed"),
    ("Avg. route completion", "score_route"),
    ("Avg. infraction penalty", "score_penalty"),
    ("Collisions with pedestrians", "collisions_pedestrian"),
    ("Collisions with vehicles", "collisions_vehicle"),
    ("Collisions with layout", "collisions_layout"),
    ("Red lights infractions", "red_light"),
    ("Stop sign infractions", "stop_infraction"),
    ("Off-road infractions", "outside_route_lanes"),
    ("Route deviations", "route_dev"),
    ("Route timeouts", "route_timeout"),
    ("Agent blocked", "vehicle_blocked"),
    ("Yield emergency vehicles infractions", "yield_emergency_vehicle_infractions"),
    ("Scenario timeouts", "scenario_timeouts"),
    ("Min speed infractions", "min_speed_infractions"),
]


def checkpoint_json(records: Sequence[Mapping[str, Any]], metrics: Mapping[str, Any] | None = None,
                    sensors: Sequence[str] = ()) -> dict:
    """Leaderboard 2.0 results/checkpoint structure (``Results.to_json``).

    Bench2Drive's tools read ``_checkpoint.records`` and, per record, ``index``, ``route_id``,
    ``status``, ``infractions``, ``scores`` and ``save_name``.  The drif metrics are added under
    the extra top-level key ``"drif_metrics"`` (ignored by those tools).
    """
    records = [dict(r) for r in records]
    n = len(records)
    if n:
        global_record = _global_record(records)
        values = [str(global_record["scores_mean"][k]) if k in global_record["scores_mean"]
                  else str(global_record["infractions"][k]) for _, k in _LABELS]
        labels = [label for label, _ in _LABELS]
    else:
        global_record, values, labels = {}, [], []
    entry_status = "Finished"
    for rec in records:
        if FAIL_CRASH in rec["status"]:
            entry_status = "Crashed"
    out = {
        "_checkpoint": {"global_record": global_record, "progress": [n, n], "records": records},
        "entry_status": entry_status,
        "eligible": _ENTRY_ELIGIBLE[entry_status],
        "sensors": list(sensors),
        "values": values,
        "labels": labels,
    }
    if metrics is not None:
        out["drif_metrics"] = dict(metrics)
    return out


# --------------------------------------------------------------------------------------------
# Output files
# --------------------------------------------------------------------------------------------

CSV_COLUMNS = (
    "index", "route_id", "scenario_name", "layout", "abilities", "status", "success",
    "score_route", "score_penalty", "score_composed", "n_collisions", "route_length",
    "distance_driven", "efficiency", "comfort",
)


def _json_safe(obj: Any) -> Any:
    """Recursively convert to plain JSON types; NaN / inf become None."""
    if isinstance(obj, Mapping):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        val = float(obj)
        return None if math.isnan(val) or math.isinf(val) else val
    if isinstance(obj, np.ndarray):
        return _json_safe(obj.tolist())
    return obj


def _atomic_write(path: str, text: str) -> None:
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp",
                               dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _dumps(obj: Any) -> str:
    return json.dumps(_json_safe(obj), indent=2, allow_nan=False) + "\n"


def _csv_text(records: Sequence[Mapping[str, Any]]) -> str:
    import io

    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for rec in records:
        drif = rec.get("drif") or {}
        row = {
            "index": rec["index"],
            "route_id": rec["route_id"],
            "scenario_name": rec.get("scenario_name"),
            "layout": drif.get("layout"),
            "abilities": "+".join(drif.get("abilities") or []),
            "status": rec["status"],
            "success": bool(drif.get("success", is_success(rec))),
            "score_route": rec["scores"]["score_route"],
            "score_penalty": rec["scores"]["score_penalty"],
            "score_composed": rec["scores"]["score_composed"],
            "n_collisions": drif.get("n_collisions"),
            "route_length": rec["meta"]["route_length"],
            "distance_driven": drif.get("distance_driven"),
            "efficiency": drif.get("efficiency"),
            "comfort": drif.get("comfort"),
        }
        writer.writerow(["" if _json_safe(row[c]) is None else row[c] for c in CSV_COLUMNS])
    return buf.getvalue()


def write_outputs(out_dir: str | os.PathLike, logs: Sequence[Mapping[str, Any]]) -> dict:
    """Score ``logs`` and write ``route_records.json``, ``routes.csv`` and, last, ``metrics.json``.

    Every file is written to a temporary file in ``out_dir`` and ``os.replace``d into place.
    NaN values are written as JSON ``null`` (and as empty CSV cells).  Returns the metrics.
    """
    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    records = [score_route(log) for log in logs]
    metrics = aggregate(records)
    _atomic_write(os.path.join(out_dir, "route_records.json"),
                  _dumps(checkpoint_json(records, metrics)))
    _atomic_write(os.path.join(out_dir, "routes.csv"), _csv_text(records))
    _atomic_write(os.path.join(out_dir, "metrics.json"), _dumps(metrics))
    return metrics


_MIN_SPEED_RE = re.compile(r"\b\d+\.?\d*%")


def efficiency_from_record(record: Mapping[str, Any]) -> float | None:
    """Driving efficiency of a record parsed from its min-speed messages, exactly as
    efficiency_smoothness_benchmark.read_from_json does (values > 1000 dropped)."""
    values = []
    for msg in (record.get("infractions") or {}).get("min_speed_infractions", []):
        match = _MIN_SPEED_RE.search(msg)
        if match:
            values.append(float(match.group().rstrip("%")))
    return _efficiency_from_values(values)
