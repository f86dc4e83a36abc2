"""Tests for drif.scoring on hand-made route logs with hand-computed answers."""

from __future__ import annotations

import copy
import csv
import json
import math
import os
import sys

import numpy as np
import pytest

try:
    from drif import scoring
except ImportError:  # running from a checkout without installing the package
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))
    from drif import scoring


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------

def make_trace(speed, yaw=None, traffic=None, dt=0.1, x0=0.0):
    """Straight-line (or given-yaw) trace integrated from the speeds."""
    speed = np.asarray(speed, dtype=float)
    n = len(speed)
    yaw = np.zeros(n) if yaw is None else np.asarray(yaw, dtype=float)
    x = np.zeros(n)
    y = np.zeros(n)
    x[0] = x0
    for i in range(1, n):
        x[i] = x[i - 1] + speed[i] * math.cos(yaw[i]) * dt
        y[i] = y[i - 1] + speed[i] * math.sin(yaw[i]) * dt
    if traffic is None:
        traffic = [None] * n
    elif np.isscalar(traffic):
        traffic = [float(traffic)] * n
    return {
        "t": [i * dt for i in range(n)], "x": x.tolist(), "y": y.tolist(), "yaw": yaw.tolist(),
        "speed": speed.tolist(), "traffic_speed": list(traffic),
    }


def make_log(route_id=1, events=(), progress_pct=100.0, dist_to_end=0.5, abilities=("Merge",),
             error=None, trace=None, distance_driven=200.0, route_length=200.0, **extra):
    log = {
        "index": route_id - 1, "route_id": route_id, "scenario_name": "HighwayCutIn",
        "abilities": list(abilities), "layout": "highway", "route_length": route_length,
        "duration_game": 20.0, "duration_system": 3.21, "progress_pct": progress_pct,
        "dist_to_end": dist_to_end, "distance_driven": distance_driven, "error": error,
        "events": list(events), "trace": trace if trace is not None else {},
    }
    log.update(extra)
    return log


def coll(t, actor, x=0.0, y=0.0, kind="vehicle", speed=5.0):
    return {"type": "collision", "kind": kind, "actor_id": actor, "actor_type": "vehicle.car",
            "ego_speed": speed, "t": t, "x": x, "y": y}


def ev(kind, t=1.0, **kw):
    d = {"type": kind, "t": t, "x": 1.0, "y": 2.0}
    d.update(kw)
    return d


def strict_json_load(path):
    def bad(token):
        raise ValueError(f"non-standard JSON constant {token}")
    with open(path, encoding="utf-8") as fh:
        return json.load(fh, parse_constant=bad)


# ---------------------------------------------------------------------------------------------
# completion and penalties
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("pct,dist,expected", [
    (99.5, 8.0, 100.0), (99.5, 12.0, 99.5), (50.0, 3.0, 50.0), (99.0, 1.0, 99.0),
    (99.004, 1.0, 99.0),  # rounded to 2 digits before the strict '> 99' test
])
def test_route_completion_rule(pct, dist, expected):
    assert scoring.route_completion(pct, dist) == pytest.approx(expected)


def test_vehicle_collision_and_red_light_multiply():
    log = make_log(events=[coll(1.0, 7), ev("red_light", t=3.0, light_id=4)],
                   progress_pct=60.0, dist_to_end=80.0)
    rec = scoring.score_route(log)
    assert rec["scores"]["score_penalty"] == pytest.approx(0.42)
    assert rec["scores"]["score_route"] == pytest.approx(60.0)
    assert rec["scores"]["score_composed"] == pytest.approx(60.0 * 0.42)
    assert len(rec["infractions"]["collisions_vehicle"]) == 1
    assert rec["infractions"]["red_light"] == ["Agent ran a red light 4 at (x=1.0, y=2.0, z=0.0)"]
    assert rec["status"] == "Failed"


def test_outside_lanes_is_one_proportional_event():
    log = make_log(events=[ev("outside_route_lanes", t=9.0, distance=40.0, percentage=20.0),
                           coll(2.0, 3, kind="pedestrian")])
    rec = scoring.score_route(log)
    assert rec["scores"]["score_penalty"] == pytest.approx(0.8 * 0.5)
    assert rec["scores"]["score_composed"] == pytest.approx(100.0 * 0.4)
    msg = rec["infractions"]["outside_route_lanes"][0]
    assert msg == ("Agent went outside its route lanes for about 40.0 meters "
                   "(20.0% of the completed route)")
    assert float(msg.split(" ")[8]) == 40.0  # the statistics manager parses word 8


@pytest.mark.parametrize("event,key,factor", [
    (ev("stop_sign", stop_id=2), "stop_infraction", 0.8),
    (ev("scenario_timeout", scenario="X"), "scenario_timeouts", 0.7),
    (ev("yield_emergency_vehicle"), "yield_emergency_vehicle_infractions", 0.7),
    (coll(1.0, 9, kind="layout"), "collisions_layout", 0.65),
    (coll(1.0, 9, kind="pedestrian"), "collisions_pedestrian", 0.5),
])
def test_single_penalty_factors(event, key, factor):
    rec = scoring.score_route(make_log(events=[event, copy.deepcopy(event) | {"t": 30.0, "x": 99.0}]))
    # two separated events of the same kind -> factor squared
    assert rec["scores"]["score_penalty"] == pytest.approx(factor ** 2)
    assert len(rec["infractions"][key]) == 2
    assert scoring.PENALTIES[key] == factor


def test_no_min_speed_penalty_and_completed_status():
    # ego at half the traffic speed the whole route: 19 checkpoints of 50 %, no penalty
    trace = make_trace([10.0] * 201, traffic=20.0)
    rec = scoring.score_route(make_log(trace=trace))
    assert rec["infractions"]["min_speed_infractions"][0] == \
        "Average speed is 50.0% of the surrounding traffic's one"
    assert rec["scores"]["score_penalty"] == 1.0
    assert rec["status"] == "Completed"  # min-speed messages count as infractions
    assert rec["drif"]["success"] is True
    # no trace -> no checkpoint -> no infraction at all -> Perfect
    assert scoring.score_route(make_log())["status"] == "Perfect"


def test_record_layout():
    rec = scoring.score_route(make_log(route_id=1711))
    assert rec["route_id"] == "RouteScenario_1711_rep0"
    assert set(rec["infractions"]) == set(scoring.INFRACTION_KEYS)
    assert len(scoring.INFRACTION_KEYS) == 12
    assert set(rec["scores"]) == {"score_route", "score_penalty", "score_composed"}
    assert set(rec["meta"]) == {"route_length", "duration_game", "duration_system"}
    for key in ("abilities", "layout", "success", "n_collisions", "distance_driven",
                "efficiency", "comfort"):
        assert key in rec["drif"]
    json.dumps(rec, allow_nan=False)


# ---------------------------------------------------------------------------------------------
# collisions
# ---------------------------------------------------------------------------------------------

def test_dedup_same_actor_within_5s_is_one():
    events = [coll(1.0, 7, x=0.0), coll(1.1, 7, x=0.5), coll(3.0, 7, x=20.0)]
    assert len(scoring.dedup_collisions(events)) == 1


def test_dedup_same_actor_after_6s_and_far_is_two():
    events = [coll(1.0, 7, x=0.0), coll(7.0, 7, x=30.0)]
    assert [e["t"] for e in scoring.dedup_collisions(events)] == [1.0, 7.0]


def test_dedup_different_actors_same_time_is_two():
    events = [coll(1.0, 7), coll(1.0, 8)]
    assert len(scoring.dedup_collisions(events)) == 2
    # the literal CollisionTest shares one 5 m location memory between actors
    assert len(scoring.dedup_collisions(events, mode="leaderboard")) == 1


def test_dedup_low_speed_contact_ignored_and_not_registered():
    events = [coll(1.0, 7, speed=0.05), coll(1.5, 7, speed=3.0)]
    kept = scoring.dedup_collisions(events)
    assert [e["t"] for e in kept] == [1.5]
    rec = scoring.score_route(make_log(events=[coll(1.0, 7, speed=0.05)]))
    assert rec["drif"]["n_collisions"] == 0 and rec["scores"]["score_penalty"] == 1.0


def test_dedup_location_memory_from_registered_collision():
    # same actor after 6 s, but the ego never left the 5 m circle -> still the same collision
    events = [coll(1.0, 7, x=0.0), coll(4.0, 7, x=2.0), coll(7.0, 7, x=4.0)]
    assert len(scoring.dedup_collisions(events)) == 1
    # the ego left (> 5 m) and came back: the location memory was forgotten -> two
    trace = {"t": [1.0, 3.0, 5.0, 7.0], "x": [0.0, 8.0, 8.0, 1.0], "y": [0.0] * 4}
    events = [coll(1.0, 7, x=0.0), coll(7.0, 7, x=1.0)]
    assert len(scoring.dedup_collisions(events)) == 1          # no intermediate position known
    assert len(scoring.dedup_collisions(events, trace=trace)) == 2


def test_dedup_leaderboard_mode_remembers_only_last_actor():
    # A at x=0, B at x=10 (new location), A again at x=20 at t=2: A is no longer the last id
    events = [coll(0.0, 1, x=0.0), coll(1.0, 2, x=10.0), coll(2.0, 1, x=20.0)]
    assert len(scoring.dedup_collisions(events, mode="leaderboard")) == 3
    assert len(scoring.dedup_collisions(events, mode="project")) == 2


# ---------------------------------------------------------------------------------------------
# statuses and success
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind,status,key,msg", [
    ("vehicle_blocked", "Failed - Agent got blocked", "vehicle_blocked",
     "Agent got blocked at (x=1.0, y=2.0, z=0.0)"),
    ("route_dev", "Failed - Agent deviated from the route", "route_dev",
     "Agent deviated from the route at (x=1.0, y=2.0, z=0.0)"),
    ("route_timeout", "Failed - Agent timed out", "route_timeout", "Route timeout."),
])
def test_failure_events(kind, status, key, msg):
    rec = scoring.score_route(make_log(events=[ev(kind, t=60.0)], progress_pct=40.0,
                                       dist_to_end=120.0))
    assert rec["status"] == status
    assert rec["infractions"][key] == [msg]
    assert rec["scores"]["score_composed"] == pytest.approx(40.0)
    assert rec["drif"]["success"] is False


def test_error_log_is_simulation_crash():
    log = make_log(error="RuntimeError: boom", progress_pct=100.0)
    rec = scoring.score_route(log)
    assert rec["status"] == "Failed - Simulation crashed"
    assert rec["drif"]["error"] == "RuntimeError: boom"
    assert rec["drif"]["success"] is False
    cp = scoring.checkpoint_json([rec], scoring.aggregate([rec]))
    assert cp["entry_status"] == "Crashed" and cp["eligible"] is False


def _record(status, **infr):
    infractions = {k: [] for k in scoring.INFRACTION_KEYS}
    infractions.update(infr)
    return {"index": 0, "route_id": "RouteScenario_1_rep0", "status": status,
            "infractions": infractions,
            "scores": {"score_route": 100.0, "score_penalty": 1.0, "score_composed": 100.0},
            "meta": {"route_length": 100.0, "duration_game": 1.0, "duration_system": 1.0},
            "drif": {"abilities": ["Merge"], "n_collisions": 0, "distance_driven": 100.0,
                     "efficiency": None, "comfort": None}}


def test_success_rule():
    ok = _record("Completed", min_speed_infractions=["Average speed is 80.0% of the surrounding traffic's one"])
    bad = _record("Completed", collisions_vehicle=["Agent collided against object ..."])
    failed = _record("Failed - Agent got blocked")
    crashed = _record("Failed - Simulation crashed")
    assert scoring.is_success(ok) and scoring.is_success(_record("Perfect"))
    assert not scoring.is_success(bad)
    assert not scoring.is_success(failed) and not scoring.is_success(crashed)
    m = scoring.aggregate([ok, bad, failed, crashed])
    assert m["SR"] == pytest.approx(25.0)


# ---------------------------------------------------------------------------------------------
# aggregate metrics
# ---------------------------------------------------------------------------------------------

def test_ability_mapping_and_ma_mean():
    logs = [
        make_log(1, abilities=["Merge", "TSign"]),                               # success
        make_log(2, abilities=["Merge"], events=[coll(1.0, 5)]),                 # collision
        make_log(3, abilities=["Overtake", "Emergency_Brake"]),                  # success (alias)
        make_log(4, abilities=["EmgBrake"], progress_pct=30.0, dist_to_end=140,
                 events=[ev("vehicle_blocked", t=70.0)]),                        # failed
        make_log(5, abilities=["TSign", "Merge"], events=[ev("red_light", light_id=1)]),
    ]
    m = scoring.aggregate([scoring.score_route(log) for log in logs])
    assert m["Merge"] == pytest.approx(100.0 / 3)
    assert m["Overtake"] == pytest.approx(100.0)
    assert m["EmgBrake"] == pytest.approx(50.0)
    assert m["TSign"] == pytest.approx(50.0)
    assert math.isnan(m["GiveWay"])
    assert m["MA_mean"] == pytest.approx((100 / 3 + 100 + 50 + 50) / 4)
    assert m["SR"] == pytest.approx(40.0)
    assert m["DS"] == pytest.approx((100 + 60 + 100 + 30 + 70) / 5)
    assert m["n_routes"] == 5


def test_tsign_junction_second_trial():
    # Bench2Drive gives a Traffic_Signs route a 2nd trial: completion past the junction and
    # no stop / red-light infraction.  Route fails (blocked) but passed the junction.
    log = make_log(1, abilities=["TSign"], progress_pct=60.0, dist_to_end=80,
                   events=[ev("vehicle_blocked", t=70.0)], tsign_junction_completion=0.4)
    m = scoring.aggregate([scoring.score_route(log)])
    assert m["TSign"] == pytest.approx(50.0)


def test_croute_and_collisions_per_km():
    logs = [
        make_log(1, events=[coll(1.0, 1), coll(1.05, 1), coll(9.0, 2, x=50.0)],
                 distance_driven=1500.0),                                         # 2 collisions
        make_log(2, events=[coll(2.0, 3, kind="layout")], distance_driven=500.0),  # 1
        make_log(3, distance_driven=2000.0),
        make_log(4, events=[coll(2.0, 4, speed=0.0)], distance_driven=1000.0),    # ignored
    ]
    recs = [scoring.score_route(log) for log in logs]
    assert [r["drif"]["n_collisions"] for r in recs] == [2, 1, 0, 0]
    m = scoring.aggregate(recs)
    assert m["CRoute"] == pytest.approx(50.0)
    assert m["Coll_per_km"] == pytest.approx(3 / 5.0)


def test_aggregate_keys_and_empty():
    m = scoring.aggregate([])
    assert tuple(m) == scoring.METRIC_KEYS
    assert m["n_routes"] == 0 and math.isnan(m["DS"])


# ---------------------------------------------------------------------------------------------
# efficiency
# ---------------------------------------------------------------------------------------------

def test_traffic_speed_sample():
    xy = np.array([[10.0, 0.0], [100.0, 0.0], [0.0, 5.0]])
    sp = np.array([10.0, 20.0, 30.0])
    assert scoring.traffic_speed_sample(np.array([0.0, 0.0]), xy, sp) == pytest.approx(20.0)
    assert scoring.traffic_speed_sample((0, 0), xy, sp, radius=50.0) == pytest.approx(20.0)
    assert scoring.traffic_speed_sample((0, 0), np.zeros((0, 2)), np.zeros(0)) is None
    assert scoring.traffic_speed_sample((0, 0), xy, sp, radius=1.0) is None


def test_efficiency_equal_speed_is_100_and_half_is_50():
    same = make_trace([10.0] * 201, traffic=10.0)  # 1 m per tick over a 200 m route
    cps = scoring.efficiency_checkpoints(same, route_length=200.0, progress_pct=100.0)
    # checkpoints close at 11, 22, ..., 198 m (18) plus the final one past 95 % -> 19
    assert len(cps) == 19 and all(v == pytest.approx(100.0) for v in cps)
    assert scoring.route_efficiency(same, 200.0, 100.0) == pytest.approx(100.0)
    half = make_trace([10.0] * 201, traffic=20.0)
    assert scoring.route_efficiency(half, 200.0, 100.0) == pytest.approx(50.0)


def test_efficiency_no_traffic_and_outliers():
    # no background vehicle at all -> every checkpoint is 100
    assert scoring.route_efficiency(make_trace([10.0] * 201), 200.0, 100.0) == pytest.approx(100.0)
    # traffic at 0.05 m/s -> 20000 % checkpoints, all dropped (> 1000) -> None
    assert scoring.route_efficiency(make_trace([10.0] * 201, traffic=0.05), 200.0, 100.0) is None
    # stopped before 95 %: no final checkpoint; first half 100 %, second half 200 %
    tr = make_trace([10.0] * 101, traffic=[10.0] * 55 + [5.0] * 46)
    cps = scoring.efficiency_checkpoints(tr, route_length=200.0, progress_pct=50.0)
    # closes at 11, 22, ..., 99 m: 9 checkpoints
    assert cps == [100.0, 100.0, 100.0, 100.0, 100.0, 200.0, 200.0, 200.0, 200.0]


def test_efficiency_from_record_matches_bench2drive_parser():
    trace = make_trace([10.0] * 201, traffic=[12.5] * 100 + [8.0] * 101)
    rec = scoring.score_route(make_log(trace=trace))
    parsed = scoring.efficiency_from_record(rec)
    assert parsed == pytest.approx(rec["drif"]["efficiency"])
    assert 80.0 < parsed < 125.0
    m = scoring.aggregate([rec, scoring.score_route(make_log(2))])  # 2nd route: no checkpoints
    assert m["Eff"] == pytest.approx(parsed)


# ---------------------------------------------------------------------------------------------
# comfort
# ---------------------------------------------------------------------------------------------

def test_comfort_constant_speed_is_100():
    assert scoring.route_comfort(make_trace([10.0] * 200)) == pytest.approx(100.0)
    assert scoring.route_comfort(make_trace([10.0] * 15)) == pytest.approx(100.0)  # one segment
    assert scoring.route_comfort(make_trace([10.0] * 2)) is None


def test_comfort_hard_braking_segment():
    speed = [15.0] * 20 + [15.0 - 0.6 * (k + 1) for k in range(20)] + [3.0] * 5
    # segment 1 (0..19) smooth; segment 2 brakes at -6 m/s^2 < -4.05; last 5 samples dropped
    assert scoring.route_comfort(make_trace(speed)) == pytest.approx(50.0)


def test_comfort_segments_name_the_broken_bound():
    speed = [15.0] * 20 + [15.0 - 0.6 * (k + 1) for k in range(20)] + [3.0] * 5
    segs = scoring.route_comfort_segments(make_trace(speed))
    assert len(segs) == 2 and len(scoring.COMFORT_CHECKS) == 6
    assert all(segs[0])                                                  # the smooth segment
    broken = {scoring.COMFORT_CHECKS[k] for k, ok in enumerate(segs[1]) if not ok}
    assert "lon accel" in broken and "yaw rate" not in broken           # -6 m/s^2, no turn
    assert scoring.route_comfort_segments(make_trace([10.0] * 2)) is None


def test_comfort_yaw_rate_units():
    # constant turn at 0.1 rad/s (5.73 deg/s): fails Bench2Drive's 0.95 bound fed in deg/s,
    # passes it in rad/s
    yaw = 0.1 * 0.1 * np.arange(60)
    trace = make_trace([5.0] * 60, yaw=yaw)
    assert scoring.route_comfort(trace) == pytest.approx(0.0)
    assert scoring.route_comfort(trace, yaw_rate_unit="rad") == pytest.approx(100.0)


def test_comfort_matches_bench2drive_reference():
    signal = pytest.importorskip("scipy.signal")

    def reference_segment(acc, ang, fwd, right):  # efficiency_smoothness_benchmark, re-derived
        w = min(7, len(acc))
        sg = lambda v, d=0: signal.savgol_filter(v, w, 2, deriv=d, delta=0.1, axis=-1)
        adj = np.zeros_like(ang)
        adj[1:] = np.cumsum(np.round(np.diff(ang) / (2 * np.pi)))
        yr = ang - 2 * np.pi * adj
        lon = np.einsum("ij,ij->i", acc, fwd)
        lat = np.einsum("ij,ij->i", acc, right)
        mag = np.hypot(acc[:, 0], acc[:, 1])
        ya, yr, lon, lat, mag = sg(yr), sg(yr), sg(lon), sg(lat), sg(mag)
        mj, lj = sg(mag, 1), sg(lon, 1)
        inb = lambda v, lo, hi: bool(np.all((v > lo) & (v < hi)))
        return all([inb(lon, -4.05, 2.40), inb(lat, -4.89, 4.89), inb(mj, -8.37, 8.37),
                    inb(lj, -4.13, 4.13), inb(ya, -1.93, 1.93), inb(yr, -0.95, 0.95)])

    rng = np.random.default_rng(3)
    n = 200
    speed = 10 + np.cumsum(rng.normal(0, 0.08, n))
    yaw = np.cumsum(rng.normal(0, 0.0006, n))
    trace = make_trace(speed, yaw=yaw)
    vel = np.column_stack([speed * np.cos(yaw), speed * np.sin(yaw)])
    acc = np.zeros_like(vel)
    acc[1:] = np.diff(vel, axis=0) / 0.1
    acc[0] = acc[1]
    ang = np.zeros(n)
    ang[1:] = np.degrees(np.diff(yaw) / 0.1)
    ang[0] = ang[1]
    fwd = np.column_stack([np.cos(yaw), np.sin(yaw)])
    right = np.column_stack([-np.sin(yaw), np.cos(yaw)])
    res = [reference_segment(acc[s:s + 20], ang[s:s + 20], fwd[s:s + 20], right[s:s + 20])
           for s in range(0, n - 19, 20)]
    expected = 100.0 * sum(res) / len(res)
    assert 0.0 < expected < 100.0  # the random trace exercises both outcomes
    assert scoring.route_comfort(trace) == pytest.approx(expected)


# ---------------------------------------------------------------------------------------------
# outputs
# ---------------------------------------------------------------------------------------------

def test_checkpoint_json_is_readable_by_bench2drive_tools():
    recs = [scoring.score_route(make_log(1)),
            scoring.score_route(make_log(2, events=[coll(1.0, 2)], progress_pct=50, dist_to_end=90))]
    cp = scoring.checkpoint_json(recs, scoring.aggregate(recs))
    assert set(cp) >= {"_checkpoint", "entry_status", "eligible", "sensors", "values", "labels"}
    assert cp["_checkpoint"]["progress"] == [2, 2]
    assert cp["entry_status"] == "Finished" and cp["eligible"] is True
    assert len(cp["values"]) == len(cp["labels"]) == 15
    g = cp["_checkpoint"]["global_record"]
    assert g["status"] == "Failed"
    assert g["scores_mean"]["score_composed"] == pytest.approx((100 + 50 * 0.6) / 2)
    # one vehicle collision over km = 0.2*1 + 0.2*0.5 = 0.3 km
    assert g["infractions"]["collisions_vehicle"] == pytest.approx(round(1 / 0.3, 3))
    # what merge_route_json.py / ability_benchmark.py do with the records
    data = json.loads(json.dumps(cp))
    succ = 0
    for rd in data["_checkpoint"]["records"]:
        rd.pop("index")
        rd["route_id"].split("_")[1]
        if rd["status"] in ("Completed", "Perfect") and all(
                len(v) == 0 for k, v in rd["infractions"].items() if k != "min_speed_infractions"):
            succ += 1
        _ = rd["scores"]["score_composed"], rd["infractions"]["stop_infraction"], rd["save_name"]
    assert succ == 1


def test_write_outputs(tmp_path, monkeypatch):
    order = []
    real_replace = os.replace

    def spy(src, dst):
        order.append(os.path.basename(dst))
        assert os.path.dirname(os.path.abspath(src)) == os.path.dirname(os.path.abspath(dst))
        real_replace(src, dst)

    monkeypatch.setattr(scoring.os, "replace", spy)
    logs = [make_log(1, abilities=["Merge"], trace=make_trace([10.0] * 201, traffic=10.0)),
            make_log(2, abilities=["GiveWay"], error="crash")]
    metrics = scoring.write_outputs(tmp_path, logs)
    assert order[-1] == "metrics.json"
    assert sorted(order) == ["metrics.json", "route_records.json", "routes.csv"]
    assert sorted(os.listdir(tmp_path)) == ["metrics.json", "route_records.json", "routes.csv"]

    m = strict_json_load(tmp_path / "metrics.json")
    assert list(m) == list(scoring.METRIC_KEYS)
    assert m["Overtake"] is None  # NaN -> null
    assert m["DS"] == pytest.approx(metrics["DS"]) and m["n_routes"] == 2
    assert m["Merge"] == pytest.approx(100.0) and m["GiveWay"] == pytest.approx(0.0)
    assert m["Eff"] == pytest.approx(100.0)

    cp = strict_json_load(tmp_path / "route_records.json")
    assert len(cp["_checkpoint"]["records"]) == 2
    assert cp["entry_status"] == "Crashed"

    with open(tmp_path / "routes.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == list(scoring.CSV_COLUMNS)
    assert [r["route_id"] for r in rows] == ["RouteScenario_1_rep0", "RouteScenario_2_rep0"]
    assert rows[0]["success"] == "True" and rows[1]["status"] == "Failed - Simulation crashed"
    assert float(rows[0]["efficiency"]) == pytest.approx(100.0)
