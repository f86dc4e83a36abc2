"""Route suites: the 220-route evaluation suite and the training route set.

A route is a JSON-serialisable dict: ``id``, ``index``, ``layout``, ``scenario``, ``abilities``,
``layout_params``, ``params`` (the sampled scenario parameters), ``seed`` (traffic randomness)
and the geometry the monitors need (reference path, corridor, stop lines, commands).
Everything follows from ``(bench seed, split, index)``, so a suite is reproducible anywhere.
"""
from __future__ import annotations

import hashlib
import json
import os

import numpy as np

from drif.sim.scenarios import SCENARIOS

SPLITS = {"eval": 0, "train": 1}


def _counts(n: int, types: list[str]) -> list[str]:
    """``n`` scenario slots spread as evenly as possible over ``types`` (in order)."""
    base, extra = divmod(n, len(types))
    return [t for i, t in enumerate(types) for _ in range(base + (1 if i < extra else 0))]


def make_route(scenario: str, seed_seq: np.random.SeedSequence, index: int) -> dict:
    sc = SCENARIOS[scenario]
    rng = np.random.default_rng(seed_seq)
    spec = sc.sample(rng)
    traffic_seed = int(rng.integers(2**31 - 1))
    route = dict(index=index, scenario=scenario, abilities=list(sc.abilities), layout=sc.layout, seed=traffic_seed)
    route.update(spec)
    ref_len = sum(s1 - s0 for _, s0, s1 in route["reference"])
    route["tick_limit"] = int(10 * (ref_len / 3.0 + 40.0))
    route = json.loads(json.dumps(route, default=float))      # plain floats, lists
    route["id"] = int(hashlib.sha1(json.dumps(route, sort_keys=True).encode()).hexdigest()[:7], 16)
    return route


def make_suite(seed: int = 2024, n_routes: int = 220, split: str = "eval",
               scenarios: list[str] | None = None) -> list[dict]:
    """The suite for ``seed``: ``n_routes`` routes, scenario types spread evenly.

    ``split`` 'eval' and 'train' draw from independent seed streams of the same distribution.
    """
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; use one of {sorted(SPLITS)}")
    types = list(scenarios or SCENARIOS)
    unknown = [t for t in types if t not in SCENARIOS]
    if unknown:
        raise ValueError(f"unknown scenario types {unknown}; known: {sorted(SCENARIOS)}")
    slots = _counts(n_routes, types)
    children = np.random.SeedSequence([seed, SPLITS[split]]).spawn(len(slots))
    return [make_route(t, children[i], i) for i, t in enumerate(slots)]


def smoke_suite(seed: int = 2024) -> list[dict]:
    """One route per scenario type."""
    return make_suite(seed, len(SCENARIOS), "eval")


def write_suite(routes: list[dict], path: str) -> None:
    tmp = f"{path}.tmp"
    with open(tmp, "w") as f:
        json.dump(routes, f, indent=1)
    os.replace(tmp, path)


def read_suite(path: str) -> list[dict]:
    with open(path) as f:
        return json.load(f)
