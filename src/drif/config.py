"""Structured configs: the schema every composed config is checked against.

Registered in Hydra's ConfigStore as ``drif_schema``; ``conf/config.yaml`` lists it first in
its defaults, so an unknown key or a wrong type fails when the config is composed.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional

from hydra.core.config_store import ConfigStore

from drif.augment import AugmentConfig
from drif.collect import PerturbConfig
from drif.control import SmoothConfig
from drif.dataset import WAYPOINT_DT, PathConfig
from drif.sensor import GridConfig

AGENTS = ("drif", "expert", "sanity_stop", "sanity_cruise")


@dataclass
class PathsConfig:
    results: str = "results"          # runs/, tables/, figures/ go below this
    cache: str = "cache"              # content-addressed datasets and checkpoints


@dataclass
class ScaleConfig:
    name: str = "default"
    eval_routes: int = 220            # routes of the evaluation suite (smoke: one per scenario type)
    train_routes: int = 220           # training routes the expert drives for data
    stage1_epochs: int = 3
    stage2_epochs: int = 2
    batch_size: int = 32
    dense_stride: int = 1             # >1: the dense heads' last convolution runs on a grid this much coarser


@dataclass
class DataConfig:
    train_routes: int = "${scale.train_routes}"  # type: ignore[assignment]
    stride: int = 2                   # log every 2nd tick (5 Hz)
    frames: int = 4                   # 1 or 4 LiDAR sweeps in the input
    risk_sources: List[str] = field(default_factory=lambda: ["R1", "R2", "R3"])
    grid: GridConfig = field(default_factory=lambda: GridConfig(res=1.0))   # 1 m cells for CPU training
    val_fraction: float = 0.1
    workers: int = 0
    perturb: Optional[PerturbConfig] = None   # DART-style recovery data while collecting: +perturb=dart
    # seconds between training waypoints (and the risk labels' future steps): a whole number of
    # logged frames (stride x 0.1 s). 0.5 is the archived blind recipe's setting (results/blind_recipe/),
    # whose waypoints were in fact 0.4 s apart (round(2.5) = 2 frames) while the risk labels read
    # them as 0.5 s (README, "The waypoint spacing")
    waypoint_dt: float = WAYPOINT_DT


@dataclass
class EncoderConfig:
    kind: str = "small_cnn"           # small_cnn | resnet
    width: int = 32


@dataclass
class AuxHeadConfig:
    n_rays: int = 360
    hidden: int = 32                  # channels of the head's full-resolution convolution (drif.model.DenseHead)


@dataclass
class StaticHeadConfig:
    classes: int = 5
    hidden: int = 32                  # as for aux; the default recipe sets 16 (conf/dense_heads/narrow.yaml)


@dataclass
class RiskHeadConfig:
    supervision: str = "relative"     # relative (pairwise hinge) | absolute (regression ablation)
    gamma: float = 1.0
    hidden: int = 32                  # as for the static head


@dataclass
class PlanHeadConfig:
    n_waypoints: int = 8
    decoder: str = "mlp"              # mlp (the committed runs) | gru (TF++'s, steps towards the navigation point)
    path: Optional[PathConfig] = None  # path=tfpp (conf/config.yaml's default): steer along predicted path checkpoints


@dataclass
class HeadsConfig:
    """A head exists when its entry is present; set it to null to remove it."""
    aux: Optional[AuxHeadConfig] = field(default_factory=AuxHeadConfig)
    static: Optional[StaticHeadConfig] = field(default_factory=StaticHeadConfig)
    risk: Optional[RiskHeadConfig] = field(default_factory=RiskHeadConfig)
    plan: PlanHeadConfig = field(default_factory=PlanHeadConfig)


@dataclass
class ModelConfig:
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    heads: HeadsConfig = field(default_factory=HeadsConfig)
    # ego inputs the model never sees (drif.model.EGO_FIELDS), e.g. [speed, accel, yaw_rate] against
    # the inertia problem (+blind=motion); null: it sees them all
    blind: Optional[List[str]] = None
    # the dense heads (aux, static, risk) convolve at 1/dense_stride of the grid, then upsample
    # their logits; 1 = at the grid (drif.model.DenseHead)
    dense_stride: int = "${scale.dense_stride}"  # type: ignore[assignment]


@dataclass
class StageConfig:
    epochs: int = 4
    lr: float = 3e-4
    batch_size: int = 32
    weight_decay: float = 0.01
    # the cosine learning-rate decay (drif.train.SCHEDULES): "epoch" steps it once an epoch (the
    # committed runs: the last of 2 epochs trains at half the peak rate), "step" once a batch, so
    # it reaches zero at the last batch
    schedule: str = "epoch"
    # the weights a stage ends with (and validates) are an exponential moving average of the
    # trained ones, updated every batch with this decay (e.g. 0.998: about the last 500 batches),
    # warmed up over the first updates (drif.train);
    # null: the trained weights themselves (the committed runs)
    ema: Optional[float] = None


@dataclass
class TrainConfig:
    stage1: StageConfig = field(default_factory=lambda: StageConfig(epochs="${scale.stage1_epochs}",  # type: ignore
                                                                     batch_size="${scale.batch_size}"))  # type: ignore
    stage2: StageConfig = field(default_factory=lambda: StageConfig(epochs="${scale.stage2_epochs}",  # type: ignore
                                                                     batch_size="${scale.batch_size}"))  # type: ignore
    stage2_aux: bool = False          # keep the auxiliary losses in stage 2
    init_from: str = "stage1"         # stage 2 starts from: stage1 | scratch | resume | <checkpoint path>
    device: str = "auto"
    loss_weights: Dict[str, float] = field(default_factory=lambda: {"plan": 1.0, "aux": 1.0, "map": 1.0, "risk": 1.0})
    augment: Optional[AugmentConfig] = None   # stage-2 shift/rotate augmentation: +augment=shift_rotate


@dataclass
class BenchConfig:
    seed: int = 2024                  # the evaluation suite is a function of this seed
    n_routes: int = "${scale.eval_routes}"  # type: ignore[assignment]
    workers: int = 0                  # 0 = all cores
    suite_file: Optional[str] = None  # read the suite from this JSON file instead of generating it
    scenarios: Optional[List[str]] = None   # restrict to these scenario types
    # the collision monitor: "overlap" counts a contact when the ego's box overlaps another's;
    # "shove" also when highway-env shoved the two apart because they would overlap within the
    # next tick (its anticipatory separation, which the overlap test never sees)
    contacts: str = "overlap"


@dataclass
class CreepConfig:
    """TF++'s creep controller for learned agents (drif.agents.drif_agent.Creep)."""
    stuck_s: float = 55.0             # stand this long before creeping (TF++: 1100 frames at 20 Hz)
    creep_s: float = 1.0              # creep this long (TF++: 20 frames)
    speed: float = 2.0                # creep target speed [m/s]
    box_ahead_m: float = 8.0          # no creep while the LiDAR has a return this far ahead ...
    box_half_width_m: float = 1.6     # ... within this half width


@dataclass
class AgentConfig:
    kind: str = "drif"                # one of AGENTS
    checkpoint: Optional[str] = None  # learned agents: evaluate this stage-2 final.pt instead of training one
    creep: Optional[CreepConfig] = None   # learned agents: +creep=tfpp
    smooth: Optional[SmoothConfig] = None  # learned agents: comfort limits on the control, +smooth=comfort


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
    data: DataConfig = field(default_factory=DataConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    train: TrainConfig = field(default_factory=TrainConfig)


#: Keys added after runs were committed -> the value that means "as before": at that value they
#: hash as if they did not exist, so adding one does not invalidate the runs (and checkpoints)
#: made before it.
ABSENT_AT = {"train.augment": None, "data.perturb": None, "agent.checkpoint": None, "agent.creep": None, "agent.smooth": None,
             "agent.smooth.rise_tau": 0.0, "agent.smooth.steer_tau": 0.0,
             "model.blind": None,
             "scale.dense_stride": 1, "model.dense_stride": 1,
             "model.heads.aux.hidden": 32, "model.heads.static.hidden": 32, "model.heads.risk.hidden": 32,
             "model.heads.plan.decoder": "mlp", "model.heads.plan.path": None, "data.waypoint_dt": 0.5,
             "train.stage1.schedule": "epoch", "train.stage2.schedule": "epoch",
             "train.stage1.ema": None, "train.stage2.ema": None, "bench.contacts": "overlap"}


def without_absent(c: dict, keys=ABSENT_AT) -> dict:
    """``c`` (a config as a plain dict) without the ``keys`` that hold their "as before" value."""
    for key, value in keys.items():
        *head, last = key.split(".")
        node = c
        for h in head:
            node = node.get(h) or {}
        if last in node and node[last] == value and type(node[last]) is type(value):
            node.pop(last)
    return c


def register() -> None:
    cs = ConfigStore.instance()
    cs.store(name="drif_schema", node=DrifConfig)
    cs.store(group="scale", name="schema", node=ScaleConfig)
