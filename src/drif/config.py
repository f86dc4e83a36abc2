"""Structured configs: the schema every composed config is checked against.

Registered in Hydra's ConfigStore as ``drif_schema``; ``conf/config.yaml`` lists it first in
its defaults, so an unknown key or a wrong type fails when the config is composed.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Optional

from hydra.core.config_store import ConfigStore

AGENTS = ("drif", "expert", "sanity_stop", "sanity_cruise")


@dataclass
class PathsConfig:
    results: str = "results"          # runs/, tables/, figures/ go below this
    cache: str = "cache"              # content-addressed datasets and checkpoints


@dataclass
class ScaleConfig:
    name: str = "default"
    eval_routes: int = 220            # routes of the evaluation suite (smoke: one per scenario type)


@dataclass
class BenchConfig:
    seed: int = 2024                  # the evaluation suite is a function of this seed
    n_routes: int = "${scale.eval_routes}"  # type: ignore[assignment]
    workers: int = 0                  # 0 = all cores
    suite_file: Optional[str] = None  # read the suite from this JSON file instead of generating it
    scenarios: Optional[List[str]] = None   # restrict to these scenario types


@dataclass
class AgentConfig:
    kind: str = "drif"                # one of AGENTS


@dataclass
class DrifConfig:
    name: str = "drif"                # the variant; runs go to <results>/runs/<name>/seed_<seed>/
    seed: int = 0
    force: bool = False               # rerun a finished run
    progress: bool = True             # progress bars
    paths: PathsConfig = field(default_factory=PathsConfig)
    scale: ScaleConfig = field(default_factory=ScaleConfig)
    bench: BenchConfig = field(default_factory=BenchConfig)
    agent: AgentConfig = field(default_factory=AgentConfig)


def register() -> None:
    cs = ConfigStore.instance()
    cs.store(name="drif_schema", node=DrifConfig)
    cs.store(group="scale", name="schema", node=ScaleConfig)
