"""Closed-loop evaluation of an agent on a route suite, in parallel worker processes.

Each route runs in a fresh environment built from its spec, so the records do not depend on
the number of workers or on the order routes finish in. A route that raises is recorded as
``Failed - Simulation crashed`` with its error, and the run goes on.
"""
from __future__ import annotations

import functools
import multiprocessing as mp
import os
import time
import traceback
from typing import Callable

from tqdm import tqdm

from drif import scoring
from drif.control import Controller

AgentFactory = Callable[[], "object"]


def run_route(route: dict, make_agent: AgentFactory, on_tick: Callable | None = None,
              contacts: str = "overlap") -> dict:
    """Drive one route with a fresh agent; returns the route log (see drif.scoring).

    ``on_tick(env, obs, out)``, if given, is called before every step with the observation and
    the agent's output (data collection records frames this way). ``contacts`` is the collision
    monitor's rule (``bench.contacts``): ``"shove"`` also logs the contacts highway-env separates
    before the boxes overlap."""
    from drif.sim.env import DrifEnv
    t0 = time.time()
    env = None
    try:
        agent = make_agent()
        env = DrifEnv(config={"route": route, "sensor": getattr(agent, "sensor", None), "contacts": contacts})
        agent.reset(route)
        ctl = Controller(smooth=getattr(agent, "smooth", None))   # the agent's comfort limits, if it has any
        obs = env.initial_obs
        done = False
        while not done:
            out = agent.act(obs, env.privileged() if agent.privileged else None)
            if on_tick is not None:
                on_tick(env, obs, out)
            action = ctl(out["waypoints"], env.vehicle.speed, out.get("target_speed"), out.get("path"))
            obs, _, done, _, _ = env.step(action)
        log = env.route_log()
    except Exception as exc:  # noqa: BLE001 - a crashed route is a result, not a stop
        err = f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=4)}"
        if env is not None and getattr(env, "route", None) is not None and hasattr(env, "events"):
            log = env.route_log(error=err)
        else:
            log = crashed_log(route, err)
    log["duration_system"] = time.time() - t0
    return log


def crashed_log(route: dict, err: str) -> dict:
    ref_len = sum(s1 - s0 for _, s0, s1 in route["reference"])
    return {"index": route["index"], "route_id": route["id"], "scenario_name": route["scenario"],
            "abilities": list(route["abilities"]), "layout": route["layout"], "route_length": ref_len,
            "duration_game": 0.0, "duration_system": 0.0, "progress_pct": 0.0, "dist_to_end": ref_len,
            "distance_driven": 0.0, "error": err, "events": [],
            "trace": {k: [] for k in ("t", "x", "y", "yaw", "speed", "traffic_speed", "progress")},
            "bg_crashes": 0}


_FN = None


def _init(fn):
    global _FN
    _FN = fn
    import torch
    torch.set_num_threads(1)


def _call(item):
    return _FN(item)


def parallel_map(fn, items: list, workers: int = 0, progress: bool = True, desc: str = "", unit: str = "it") -> list:
    """``[fn(x) for x in items]`` over worker processes (spawned; ``fn`` must be picklable),
    with a progress bar; results in input order. ``workers`` 0 = all cores."""
    workers = workers or os.cpu_count() or 1
    workers = max(1, min(workers, len(items)))
    bar = tqdm(total=len(items), desc=desc, disable=not progress, unit=unit)
    out = [None] * len(items)
    if workers == 1:
        _init(fn)
        for k, x in enumerate(items):
            out[k] = _call(x)
            bar.update()
    else:
        ctx = mp.get_context("spawn")
        with ctx.Pool(workers, initializer=_init, initargs=(fn,)) as pool:
            for k, res in pool.imap_unordered(_indexed, list(enumerate(items))):
                out[k] = res
                bar.update()
    bar.close()
    return out


def _indexed(kx):
    k, x = kx
    return k, _call(x)


def evaluate(routes: list[dict], make_agent: AgentFactory, workers: int = 0,
             progress: bool = True, desc: str = "routes", contacts: str = "overlap") -> list[dict]:
    """Run every route; returns the logs in suite order. ``workers`` 0 = all cores."""
    return parallel_map(functools.partial(run_route, make_agent=make_agent, contacts=contacts), routes, workers,
                        progress, desc, "route")
