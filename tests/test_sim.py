"""The benchmark: layouts, suites, scenario events, background traffic, determinism."""
import copy
import hashlib
import os

import numpy as np
import pytest

from drif.agents.base import SanityCruise, SanityStop
from drif.agents.expert import Expert
from drif.control import Controller
from drif.evaluate import evaluate, run_route
from drif.run import numpy_simd
from drif.scoring import ABILITIES, score_route
from drif.sim import layouts as L
from drif.sim.env import DrifEnv
from drif.sim.geometry import box_corners, box_gap
from drif.sim.routes import make_route, make_suite, smoke_suite, write_suite
from drif.sim.scenarios import SCENARIOS


def route_of(scenario, k=0, seed=2024):
    return [r for r in make_suite(seed, 220) if r["scenario"] == scenario][k]


def drive(route, agent, until=None, hook=None, **config):
    """Run ``agent`` on ``route``; ``hook(env)`` is called after every tick. ``config``: more of
    DrifEnv's config (``contacts=...``)."""
    env = DrifEnv(config={"route": route, **config})
    agent.reset(route)
    ctl = Controller()
    obs, done = env.observe(), False
    while not done and (until is None or env.t < until):
        out = agent.act(obs, env.privileged() if agent.privileged else None)
        obs, _, done, _, _ = env.step(ctl(out["waypoints"], env.vehicle.speed, out.get("target_speed")))
        if hook:
            hook(env)
    return env


def types(env):
    return [e["type"] for e in env.events]


# ------------------------------------------------------------------ layouts and suites
@pytest.mark.parametrize("name", sorted(L.BUILDERS))
def test_layouts_build(name):
    lay = L.build(name)
    assert lay.paths and all(p.length > 100 for p in lay.paths.values())
    assert len(lay.network.graph) > 0
    if name in ("signalized", "priority"):
        assert lay.conflicts("WS", "NS"), "crossing straights must conflict"
        assert not lay.conflicts("WS", "WL"), "paths that only diverge do not conflict"
        assert "junction" in lay.meta
    if name == "roundabout":
        assert any(lay.conflicts("E2", b) for b in lay.paths if b[0] != "E")



def test_conflict_windows_skip_only_segments_too_far_apart():
    """``_compute_conflicts`` skips a pair of segments whose bounding boxes are more than the
    radius apart; with the boxes made infinite (no pair skipped) every window is the same, at the
    layouts' radius and at wider ones (where lanes side by side come within it)."""
    found = far = 0
    for name in sorted(L.BUILDERS):
        lay, ref = L.build(name), L.build(name)
        for sg in ref.segments.values():
            sg.path.__dict__["bbox"] = (-np.inf, -np.inf, np.inf, np.inf)
        for a in lay.paths:
            for b in lay.paths:
                for r in (3.4, 5.0, 8.0):          # the layouts' radius, and wider ones
                    win = ref._compute_conflicts(a, b, radius=r)
                    assert lay._compute_conflicts(a, b, radius=r) == win, (name, a, b, r)
                    found += len(win)
        boxes = [sg.path.bbox for sg in lay.segments.values()]
        far += sum(box_gap(p, q) > 3.5 for p in boxes for q in boxes)
    assert found > 20 and far > 100                 # windows to compare, and pairs the boxes skip


#: sha256 of the default suite as ``drif.run`` writes it (``suite.json``): what the committed
#: next-recipe runs drove, built alike on an AVX2-only AMD EPYC and, with drif's numpy pin, on an
#: AVX-512 Intel Xeon (without the pin that Xeon builds the earlier runs' suite, 06b74b8b...)
DEFAULT_SUITE_SHA = "66ff6fc14194ce0e06cbf45b26b8513fc00b7f96493c91f42c98317c7291f389"


def test_suite_is_deterministic_across_cpus_spread_and_disjoint_from_training(tmp_path):
    a, b = make_suite(2024, 220), make_suite(2024, 220)
    assert a == b and len(a) == 220
    write_suite(a, str(tmp_path / "suite.json"))
    digest = hashlib.sha256((tmp_path / "suite.json").read_bytes()).hexdigest()
    assert digest == DEFAULT_SUITE_SHA, ("this machine builds another route suite than the committed runs drove: "
                                         f"numpy's kernels here round differently ({numpy_simd()})")
    counts = {t: sum(r["scenario"] == t for r in a) for t in SCENARIOS}
    assert min(counts.values()) >= 15
    for ab in ABILITIES:
        assert sum(ab in SCENARIOS[t].abilities for t in SCENARIOS) >= 2, ab
    train = make_suite(2024, 440, split="train")
    assert not {r["id"] for r in a} & {r["id"] for r in train}
    assert make_suite(7, 220) != a
    smoke = smoke_suite()
    assert sorted(r["scenario"] for r in smoke) == sorted(SCENARIOS)


def test_unknown_scenario_and_split_fail_clearly():
    with pytest.raises(ValueError, match="unknown scenario"):
        make_suite(1, 3, scenarios=["NoSuchThing"])
    with pytest.raises(ValueError, match="unknown split"):
        make_suite(1, 3, split="test")


# ------------------------------------------------------------------ scenario events
def test_lead_really_brakes_and_cruise_hits_it():
    r = route_of("HardBrake")
    seen = []
    env = drive(r, SanityCruise(), until=r["params"]["t_trigger"] + 6,
                hook=lambda e: seen.append(e.lead.action["acceleration"] if e.lead in e.traffic.actors else 0.0))
    assert min(seen) <= -6.0
    assert "collision" in types(env)


def test_a_hit_vehicle_stops_for_good_unless_it_drives_on():
    """README (The benchmark, where we differ): a background vehicle the ego hits brakes to a
    standstill and stays there (highway-env's crashed rule), so the `HardBrake` lead that
    cruise hits never resumes and is pushed; results/hit_vehicles/drive.py's ``drive_on`` keeps
    its controller, and the lead drives off once its hold ends."""
    import importlib.util
    import os

    from drif.sim.traffic import Actor
    r = route_of("HardBrake")
    end = r["params"]["t_trigger"] + r["params"]["hold"] + 8

    def lead_after_resume():
        seen = []
        env = drive(r, SanityCruise(), until=end,
                    hook=lambda e: seen.append(e.lead.speed) if e.lead_state == "resumed" else None)
        return env, seen

    env, stop = lead_after_resume()
    assert len(stop) > 40 and max(stop) < 0.1, "the hit lead should stand for the rest of the route"
    assert sum(e["type"] == "collision" for e in env.events) > 40        # contact tick after tick
    path = os.path.join(os.path.dirname(__file__), "..", "results", "hit_vehicles", "drive.py")
    spec = importlib.util.spec_from_file_location("hit_vehicles_drive", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert "clip_actions" not in Actor.__dict__
    try:
        mod.drive_on()
        _, on = lead_after_resume()
    finally:
        del Actor.clip_actions                 # back to highway-env's, inherited
    assert len(on) > 40 and max(on) > 5.0, "with drive_on the lead should drive off after its hold"


def test_the_shove_rule_logs_the_contacts_highway_env_separates_and_drives_the_same():
    """bench.contacts=shove: highway-env shoves two boxes apart when they would overlap within the
    next tick (its impact), so the overlap test first sees the ego's contact with the stopped car a
    tick late, or never. The shove rule logs it when the shove happens, and changes no position."""
    r = route_of("StoppedVehicle")
    runs = {}
    for rule in ("overlap", "shove"):
        path = []
        env = drive(r, SanityCruise(), hook=lambda e: path.append(tuple(e.vehicle.position)), contacts=rule)
        runs[rule] = path, [(e["t"], e["actor_id"]) for e in env.events if e["type"] == "collision"]
    (path_o, hits_o), (path_s, hits_s) = runs["overlap"], runs["shove"]
    assert path_o == path_s                                    # the rule only counts
    assert hits_o and set(hits_o) < set(hits_s)               # every overlap contact, and more
    first = min(hits_o)
    assert min(hits_s) < first and min(hits_s)[1] == first[1]  # the same car, a tick before the overlap


def test_cut_in_really_cuts_in():
    r = route_of("CutIn")
    env = drive(r, Expert(), until=25)
    p = env.layout.paths[r["ego"]["path"]]
    _, lat = p.project(env.cutter.position[None])
    assert env.cut_state == "cutting" and abs(lat[0]) < 0.6


def _red_on_arrival(route):
    from drif.sim.layouts import LightCycle
    r = copy.deepcopy(route)
    group = r["stop_lines"][0]["group"]
    cyc = dict(r["layout_params"]["cycle"])
    for off in np.arange(0, 60, 0.5):
        c = LightCycle(**dict(cyc, offset=float(off)))
        if all(c.state(group, t) == "red" for t in np.arange(0, 16, 0.5)):
            r["layout_params"]["cycle"] = dict(cyc, offset=float(off))
            return r
    raise AssertionError("no offset gives a long red")


def test_light_turns_red_and_a_runner_is_flagged():
    r = _red_on_arrival(route_of("SignalizedJunction"))
    r["ego"]["speed0"] = 11.0
    env = drive(r, SanityCruise(), until=25)
    assert "red_light" in types(env)
    cyc = env.layout.cycle
    states = {cyc.state(0, t) for t in np.arange(0, cyc.period, 0.5)}
    assert states == {"green", "amber", "red"}


def test_red_light_runner_crosses_on_red():
    r = route_of("RedLightRunner")
    crossed = []

    def hook(env):
        ru = env.runner
        if ru and ru in env.traffic.actors and not crossed:
            stop = env.layout.paths[ru.path_name].length and [sl for sl in env.layout.stop_lines if ru.path_name in sl.at][0]
            if ru.s + ru.LENGTH / 2 > stop.at[ru.path_name]:
                crossed.append(env.layout.cycle.state(stop.group, env.t))
    drive(r, Expert(), until=40, hook=hook)
    assert crossed == ["red"]


def test_emergency_vehicle_arrives_and_cruise_fails_to_yield():
    r = route_of("EmergencyVehicle")
    gaps = []

    def hook(env):
        ev = [a for a in env.traffic.actors if a.flags["emergency"]]
        if ev:
            gaps.append(np.linalg.norm(ev[0].position - env.vehicle.position))
    env = drive(r, SanityCruise(), hook=hook)
    assert min(gaps) < 25.0          # it closes up to IDM following distance
    assert "yield_emergency_vehicle" in types(env)


def test_stop_sign_needs_a_full_stop():
    r = route_of("StopSign")
    env = drive(r, SanityCruise(), until=30)
    assert "stop_sign" in types(env)
    env = drive(r, Expert())
    assert "stop_sign" not in types(env) and env.ended == "completed"


def test_stopped_vehicle_stays_and_expert_overtakes():
    r = route_of("StoppedVehicle")
    env = drive(r, Expert())
    parked = [a for a in env.traffic.actors if a.flags["parked"]]
    assert parked and parked[0].speed == 0.0
    assert env.ended == "completed" and "collision" not in types(env)


@pytest.mark.parametrize("scenario", ["SignalizedJunction", "MinorRoadEntry", "RoundaboutYield"])
def test_background_traffic_does_not_crash_into_itself(scenario):
    env = drive(route_of(scenario, 1), SanityStop(), until=45)
    assert env.bg_crashes == 0
    assert env.traffic.actors, "traffic must keep flowing"


# ------------------------------------------------------------------ agents and scoring
def test_sanity_stop_scores_close_to_zero_and_expert_completes():
    routes = [route_of(s) for s in ("OnRampMerge", "Construction", "HardBrake", "RoundaboutYield")]
    stop = [score_route(l)["scores"]["score_composed"] for l in evaluate(routes, SanityStop, 1, False)]
    assert max(stop) < 10.0
    expert = [score_route(l) for l in evaluate(routes, Expert, 1, False)]
    assert all(r["drif"]["success"] for r in expert), [r["status"] for r in expert]


def _strip(log):
    log = dict(log)
    log.pop("duration_system")
    return log


def records(folder) -> dict:
    """A run folder's route records by suite index, less their wall time (``drif.report.driven``)."""
    import json
    from drif.report import driven
    with open(os.path.join(folder, "route_records.json")) as f:
        return {r["index"]: driven(r) for r in json.load(f)["_checkpoint"]["records"]}


def test_the_expert_drives_the_committed_records(tmp_path):
    """The simulator and the expert, as they are now, give the committed expert row's route
    records (results/runs/expert/seed_0, made under the OpenBLAS pin on a family-26 EPYC at 753150c, the same
    records as results/sweep_narrow_heads/runs/expert/seed_0's of b9583c6 on an AVX-512 EPYC, and route for route the
    records the AVX2 EPYC made at f6a1bb3, results/wide_heads_recipe/; the datasets' shard digests
    show the expert drives alike on the Intel Xeon), wall time aside: a speed-up that
    changes a single bit of a drive fails here. Routes whose traffic yields at conflict zones,
    queues at a junction box and follows leaders."""
    from drif.scoring import write_outputs

    committed = records(os.path.join(os.path.dirname(__file__), "..", "results", "runs", "expert", "seed_0"))
    scenarios = ("RoundaboutYield", "SignalizedJunction", "MinorRoadEntry", "CutIn")
    routes = [route_of(s) for s in scenarios]
    write_outputs(tmp_path, [run_route(r, Expert) for r in routes])      # as a run writes them
    now = records(tmp_path)
    for scenario, route in zip(scenarios, routes):
        assert now[route["index"]]["scenario_name"] == committed[route["index"]]["scenario_name"] == scenario
        assert now[route["index"]] == committed[route["index"]], scenario


def test_the_rule_agent_drives_as_on_avx2_machines_where_openblas_kernels_parted_them(tmp_path):
    """Routes 175 and 196 of the default suite: `sanity_cruise` drove them otherwise where numpy's
    OpenBLAS ran its SkylakeX kernels (results/sweep_narrow_heads/runs/, made on an AVX-512 AMD EPYC of family 25) than
    where it ran its Haswell ones (results/sweep_from_nothing/, an AVX2 EPYC): their ``ddot`` rounds
    a dot product of 2-vectors otherwise. Importing drif pins Haswell's (drif.BLAS_PINS,
    results/openblas/), so every machine that can run them drives the second, wall time aside, as the
    promoted sweep (results/runs/, made under the pin) did."""
    from drif.scoring import write_outputs

    results = os.path.join(os.path.dirname(__file__), "..", "results")
    haswell = records(os.path.join(results, "sweep_from_nothing", "runs", "sanity_cruise", "seed_0"))
    skylakex = records(os.path.join(results, "sweep_narrow_heads", "runs", "sanity_cruise", "seed_0"))
    pinned = records(os.path.join(results, "runs", "sanity_cruise", "seed_0"))
    suite = {r["index"]: r for r in make_suite(2024, 220)}
    write_outputs(tmp_path, [run_route(suite[i], SanityCruise) for i in (175, 196)])
    now = records(tmp_path)
    for i in (175, 196):
        assert haswell[i] != skylakex[i]                    # the two kernels drive these routes apart
        assert now[i] == haswell[i] == pinned[i], i


def test_same_seed_same_records_whatever_the_worker_count():
    routes = [route_of(s) for s in ("CutIn", "SignalizedJunction", "LaneDrop")]
    one = evaluate(routes, Expert, workers=1, progress=False)
    two = evaluate(routes, Expert, workers=2, progress=False)
    assert [_strip(l) for l in one] == [_strip(l) for l in two]


def test_a_route_that_raises_is_recorded_and_the_run_goes_on():
    good = route_of("HardBrake")
    bad = copy.deepcopy(good)
    bad["index"] = good["index"] + 1
    bad["ego"]["path"] = "NoSuchLane"
    logs = evaluate([good, bad], SanityStop, workers=1, progress=False)
    recs = [score_route(l) for l in logs]
    assert recs[1]["status"] == "Failed - Simulation crashed"
    assert "NoSuchLane" in logs[1]["error"]
    assert recs[0]["status"] != "Failed - Simulation crashed"


def test_controller_steers_toward_waypoints_and_tracks_speed():
    c = Controller()
    straight = np.stack([np.arange(1, 9) * 5.0, np.zeros(8)], 1)
    a = c(straight, speed=5.0, target_speed=10.0)
    assert a[0] > c(straight, speed=5.0, target_speed=5.0)[0] and abs(a[1]) < 1e-6
    right = np.stack([np.arange(1, 9) * 5.0, np.arange(1, 9) * 1.5], 1)
    assert c(right, speed=5.0)[1] > 0.1
    assert c(np.zeros((8, 2)), speed=3.0, target_speed=0.0)[0] < -0.5     # brake hard to a stop


def test_controller_steers_along_the_path_when_one_is_given():
    """TF++'s path checkpoints: a creeping agent's waypoints bunch at the ego (under 1 m: no
    steering at all), its path still says where the lane goes."""
    bunched = np.stack([np.arange(1, 9) * 0.1, np.zeros(8)], 1)
    left = np.stack([np.arange(1, 21) * 1.0, -0.05 * np.arange(1, 21) ** 2], 1)
    a = Controller()(bunched, speed=0.5, target_speed=1.0)
    b = Controller()(bunched, speed=0.5, target_speed=1.0, path=left)
    assert a[1] == 0.0 and b[1] < -0.1 and a[0] == b[0]                   # it changes the steering only


def test_registered_gymnasium_environments():
    import gymnasium as gym
    import drif.sim  # noqa: F401  registers the ids
    env = gym.make("drif/HardBrake-v0")
    obs, _ = env.reset()
    assert set(obs) == {"ego_state", "command", "nav_point"}
    obs, _, term, trunc, info = env.step(env.action_space.sample())
    assert obs["ego_state"].shape == (3,) and "events" in info
    r = route_of("StopSign")
    env = gym.make("drif/route-v0", config={"route": r})
    env.reset()
    assert env.unwrapped.route["scenario"] == "StopSign"


def test_routes_are_150_to_400_m():
    lengths = [sum(s1 - s0 for _, s0, s1 in r["reference"]) for r in make_suite(2024, 220)]
    assert 150 <= min(lengths) and max(lengths) <= 400, (min(lengths), max(lengths))


def test_cone_collisions_have_ids_that_do_not_depend_on_the_process():
    # a cone's actor id is 10,000 + its index on the road (it was 10,000 + id(o) % 10,000, which changes
    # from process to process and let two cones share an id, merging their collisions)
    env = drive(route_of("Construction"), SanityCruise())
    cones = [e for e in env.events if e["type"] == "collision" and e["actor_type"] == "static.cone"]
    assert cones
    for e in cones:
        k = e["actor_id"] - 10_000
        assert 0 <= k < len(env.road.objects)
        o = env.road.objects[k]
        assert np.hypot(o.position[0] - e["x"], o.position[1] - e["y"]) < 6


# ------------------------------------------------------------------ exact speed-ups
def _reference_project(path, xy, g0=0, g1=None):
    """The nearest-segment search as the committed runs computed it: (M, S, 2) arrays and
    np.einsum on the window's sub-arrays."""
    g1 = len(path.seg_len) if g1 is None else g1
    s_w, seg_len, d = path.s[g0:g1 + 1], path.seg_len[g0:g1], path._dir[g0:g1]
    p = np.atleast_2d(np.asarray(xy, float))
    rel = p[:, None, :] - path.xy[g0:g1][None]
    t = np.einsum("msk,sk->ms", rel, d)
    perp = rel - np.clip(t, 0.0, seg_len[None, :])[..., None] * d[None]
    j = np.argmin(np.einsum("msk,msk->ms", perp, perp), axis=1)
    m = np.arange(len(p))
    tj = t[m, j]
    tj = np.where((j > 0) & (tj < 0), 0.0, tj)
    tj = np.where((j < len(seg_len) - 1) & (tj > seg_len[j]), seg_len[j], tj)
    r = rel[m, j]
    return s_w[j] + tj, -r[:, 0] * d[j, 1] + r[:, 1] * d[j, 0]


def test_projection_equals_the_einsum_search_bit_for_bit():
    from drif.sim.geometry import Path
    rng = np.random.default_rng(3)
    for trial in range(300):
        u = np.linspace(0, 1, int(rng.integers(5, 300)))
        if trial % 3 == 0:
            pts = np.stack([u * rng.uniform(50, 400), rng.uniform(-40, 40) * np.sin(u * rng.uniform(0, 8))], 1)
        elif trial % 3 == 1:
            a = u * rng.uniform(3, 7)
            pts = np.stack([30 * np.cos(a), 30 * np.sin(a)], 1)
        else:                                               # sharp corners
            pts = np.cumsum(rng.normal(size=(len(u) // 10 + 2, 2)) * 20, 0)
        path = Path(pts + rng.uniform(-2000, 2000, 2))
        n_seg = len(path.seg_len)
        m = int(rng.choice([1, 2, 33]))
        q = path.xy[rng.integers(0, len(path.xy), m)] + rng.normal(size=(m, 2)) * rng.choice([0.0, 5, 200])
        g0 = int(rng.integers(0, max(1, n_seg - 2)))
        g1 = int(rng.integers(g0 + 1, n_seg + 1))
        for lo, hi in ((0, n_seg), (g0, g1)):
            s_ref, lat_ref = _reference_project(path, q, lo, hi)
            s_new, lat_new = path._project(np.atleast_2d(q), lo, hi)
            assert np.array_equal(s_ref, s_new) and np.array_equal(lat_ref, lat_new), \
                f"trial {trial}: the projection differs from the einsum search (np.einsum rounds differently on this CPU?)"
    s0, l0 = _reference_project(path, q)
    assert all(np.array_equal(x, y) for x, y in zip(path.project(q), (s0, l0)))


def test_scalar_lookups_and_clip_equal_the_array_versions():
    from drif.sim.geometry import Path
    from drif.sim.traffic import clip
    path = Path(np.cumsum(np.random.default_rng(0).normal(size=(40, 2)) * 10, 0) + 1000)
    for s in list(np.random.default_rng(1).uniform(-20, path.length + 20, 500)) + [0.0, path.length, float(path.s[5])]:
        xy, h = path.at(np.array([s]))
        assert np.array_equal(path.point_at(s), xy[0]) and path.heading_at_scalar(s) == h[0]
    for x in (-0.0, 0.0, 1e-300, -9.5, 0.7, 0.71, float("inf"), -float("inf")):
        for lo, hi in ((-9.0, 2.0), (0.0, 1.0), (-0.0, 0.0)):
            a, b = float(np.clip(x, lo, hi)), clip(x, lo, hi)
            assert a == b and np.signbit(a) == np.signbit(b), (x, lo, hi)
    assert np.isnan(clip(float("nan"), 0.0, 1.0))


def _reference_idm(v, v0, gap, v_lead, a_max=2.0, b=3.0, T=1.3, s0=2.5, delta=4.0):
    """The IDM as numpy array arithmetic, the form drif used before ``idm_accel`` went per element."""
    v0 = np.maximum(v0, 0.1)
    free = a_max * (1.0 - (np.maximum(v, 0.0) / v0) ** delta)
    s_star = s0 + np.maximum(0.0, v * T + v * (v - v_lead) / (2.0 * np.sqrt(a_max * b)))
    inter = a_max * (s_star / np.maximum(gap, 0.1)) ** 2
    return free - np.where(np.isfinite(gap), inter, 0.0)


def test_idm_accel_equals_the_numpy_formula():
    """The traffic and the expert use the per-element IDM; it must give the numpy formula's
    values bit for bit (and the same first minimum), leaders at infinity, tiny gaps and a
    standing or reversing ego included."""
    from drif.sim.traffic import idm_accel
    rng = np.random.default_rng(0)
    for trial in range(3000):
        n = int(rng.integers(1, 7))
        v = float(rng.choice([rng.uniform(-1.0, 30.0), 0.0, -0.0]))
        v0 = float(rng.choice([rng.uniform(0.0, 35.0), 0.05, 0.1]))
        gaps = [np.inf] + list(rng.uniform(-5.0, 120.0, n - 1)) + [0.1, 0.05]
        vl = [0.0] + list(np.maximum(rng.uniform(-3.0, 30.0, n - 1), 0.0)) + [0.0, 3.0]
        kw = dict(a_max=float(rng.uniform(1, 3)), b=float(rng.uniform(2, 4)), T=float(rng.uniform(0.8, 2)))
        a = _reference_idm(v, v0, np.array(gaps), np.array(vl), **kw)
        b = idm_accel(v, v0, gaps, vl, **kw)
        assert np.array_equal(a, np.array(b)), trial
        assert int(np.argmin(a)) == min(range(len(b)), key=b.__getitem__), trial


def test_road_step_with_pre_checks_equals_highway_env_road_step(monkeypatch):
    """DrifRoad skips the pairs highway-env's spherical pre-check rejects; a route driven with
    highway-env's own Road.step must give the same log, collisions included."""
    from highway_env.road.road import Road
    from drif.sim import env as E
    route = route_of("HardBrake")
    fast = run_route(route, SanityCruise)
    monkeypatch.setattr(E.DrifRoad, "step", Road.step)
    monkeypatch.setattr(E, "PRECHECK_SLACK_M", 1e9)          # the monitor's pre-checks keep every pair
    slow = run_route(route, SanityCruise)
    assert any(e["type"] == "collision" for e in fast["events"])
    assert _strip(fast) == _strip(slow)


def test_ray_cast_ignores_boxes_beyond_range_exactly():
    from drif.sensor import cast_rays
    rng = np.random.default_rng(5)
    for _ in range(20):
        n = int(rng.integers(1, 25))
        xy = rng.uniform(-120, 120, (n, 2))
        boxes = box_corners(xy, rng.uniform(-3, 3, n), rng.uniform(3, 12, n), rng.uniform(1.5, 3, n))
        got = cast_rays((1.0, -2.0), boxes, 360, 70.0, 0.3)
        far = cast_rays((1.0, -2.0), boxes, 360, 1e6, 0.3)            # nothing left out
        assert np.array_equal(got, np.minimum(far, 70.0))
