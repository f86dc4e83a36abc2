"""Figures. ``python -m drif.figures label_generation [--scenario CutIn] [--frame 40] [--out F]``
draws the paper's pairwise-label-generation figure for any frame of a collected dataset.
"""
from __future__ import annotations

import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

CLASS_COLORS = {0: "#9e9e9e", 1: "#4c9be8", 2: "#f5a623", 3: "#e8384f"}
CLASS_LABELS = {0: "none", 1: "R3 occupancy", 2: "R2 corridor", 3: "R1 overlap"}


def save_figure(fig, out: str, dpi: int = 100) -> str:
    """Write atomically (temporary file, then rename) and close the figure."""
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    tmp = out + ".tmp.png"
    fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
    os.replace(tmp, out)
    return out


def bev_image(bev: np.ndarray, static: np.ndarray | None = None) -> np.ndarray:
    """RGB picture of the sensor tensor (and the static map underneath, if given)."""
    h, w = bev.shape[1:]
    img = np.ones((h, w, 3)) * 0.12
    if static is not None:
        img[static == 1] = (0.25, 0.25, 0.28)
        img[np.isin(static, (2, 3))] = (0.55, 0.55, 0.55)
    n_hist = bev.shape[0] - 6
    vis, road, mark = bev[n_hist], bev[n_hist + 1], bev[n_hist + 2]
    img[vis > 0] = img[vis > 0] * 0.7 + 0.3 * np.array([0.2, 0.3, 0.2])
    img[road > 0] = (0.35, 0.42, 0.35)
    img[mark > 0] = (0.9, 0.9, 0.9)
    for k in range(n_hist):
        a = 0.4 + 0.6 * (k + 1) / n_hist
        img[bev[k] > 0] = (a, a * 0.9, 0.2)
    for k, c in enumerate(((1, 0, 0), (1, 0.7, 0), (0, 1, 0))):
        img[bev[n_hist + 3 + k] > 0] = c
    return img


def draw_label_generation(frame: dict, grid, out: str, n_pairs: int = 12, seed: int = 0) -> str:
    """BEV, the ego's and the agents' futures, candidates coloured by class, some labelled pairs."""
    risk = frame["risk"]
    ext = (grid.y_min, grid.y_max, grid.x_min, grid.x_max)     # imshow: columns = y, rows = x (front up)
    fig, axes = plt.subplots(1, 2, figsize=(11, 8.5))
    ax = axes[0]
    ax.imshow(bev_image(frame["bev"], frame["static"]), extent=ext, origin="upper")
    ax.set_title("BEV sensor input and futures")
    ef = frame["ego_future"]
    ax.plot(np.r_[0, ef[:, 1]], np.r_[0, ef[:, 0]], "-o", c="lime", ms=3, lw=2, label="ego future (expert)")
    for k, af in enumerate(frame["agent_futures"]):
        ax.plot(af[:, 1], af[:, 0], "-", c="cyan", lw=1, alpha=0.8, label="agent futures" if k == 0 else None)
        ax.plot(af[0, 1], af[0, 0], "s", c="cyan", ms=3)
    ax.add_patch(plt.Rectangle((-1.0, -2.5), 2.0, 5.0, color="lime"))
    ax.legend(loc="lower left", fontsize=8)
    ax = axes[1]
    ax.imshow(bev_image(frame["bev"], frame["static"]) * 0.5, extent=ext, origin="upper")
    p, cls = risk["points"], risk["classes"]
    for c in (0, 1, 2, 3):
        m = cls == c
        ax.scatter(p[m, 1], p[m, 0], s=10, c=CLASS_COLORS[c], label=f"{CLASS_LABELS[c]} ({m.sum()})", zorder=3)
    rng = np.random.default_rng(seed)
    pairs, y = risk["pairs"], risk["labels"]
    shown = []
    for lab in (1, -1, 0):
        idx = np.flatnonzero(y == lab)
        shown += list(rng.choice(idx, size=min(len(idx), n_pairs // 3), replace=False)) if len(idx) else []
    for k in shown:
        i, j = pairs[k]
        (xi, yi), (xj, yj) = p[i], p[j]
        ax.plot([yi, yj], [xi, xj], "-", c="white", lw=0.8, zorder=4)
        ax.text((yi + yj) / 2, (xi + xj) / 2, {1: "+1", -1: "-1", 0: "0"}[int(y[k])], color="white", fontsize=8,
                ha="center", bbox=dict(fc="black", alpha=0.6, pad=1, lw=0))
    ax.set_title(f"candidates by class; {len(shown)} of {len(pairs)} pairs with y_ij")
    ax.legend(loc="lower left", fontsize=8)
    for a in axes:
        a.set_xlabel("y [m] (right)")
        a.set_ylabel("x [m] (forward)")
        a.set_xlim(grid.y_min, grid.y_max)
        a.set_ylim(grid.x_min, grid.x_max)
    fig.tight_layout()
    return save_figure(fig, out, 110)


def _run_artifacts(run: str, caches: bool = True) -> dict:
    """The run's artifact paths, with ``ckpt`` the stage-2 checkpoint to load: the run folder's
    own ``checkpoints/final.pt`` if there (the folder was moved since it ran), else the one the
    run recorded. Stops with one line when the run is not a learned one, or when the checkpoint
    (and, with ``caches``, the label cache and dataset) is missing: none of them are committed."""
    p = os.path.join(run, "run.json")
    if not os.path.exists(p):
        raise SystemExit(f"drif.figures: {p} not found; run the variant first (python -m drif.run +ablation=drif)")
    import json
    with open(p) as f:
        summary = json.load(f)
    prov = summary["provenance"]
    art = dict(prov.get("artifacts") or {})
    if "ckpt" not in art and "stage2" not in art:
        raise SystemExit(f"drif.figures: {run} is not a learned variant (it has no checkpoint)")
    recorded = art.get("ckpt") or os.path.join(art["stage2"], "final.pt")
    here = os.path.join(run, "checkpoints", "final.pt")
    art["ckpt"] = here if os.path.exists(here) else recorded
    remake = (prov.get("command") or f"python -m drif.run +ablation={summary.get('name', '<name>')} "
              f"seed={summary.get('seed', 0)}") + " force=true"
    need = [("checkpoint", art["ckpt"] if os.path.exists(art["ckpt"]) else here)]
    if caches:
        if "labels" not in art or "dataset" not in art:
            raise SystemExit(f"drif.figures: {run} evaluated an existing checkpoint and records no label cache; "
                             "draw the risk fields from the run that trained it")
        need += [("label cache", art["labels"]), ("dataset", art["dataset"])]
    for what, path in need:
        if not os.path.exists(path):     # checkpoints and caches are not committed
            where = "" if os.path.isabs(path) else f" (relative to {os.getcwd()}: run from the project root)"
            raise SystemExit(f"drif.figures: the {what} of {run} is not here ({path}{where}); "
                             f"remake the run first: {remake}")
    return art


def draw_risk_fields(run: str, out: str, per_type: int = 1, types=None) -> str:
    """The paper's Fig. 4: BEV input, predicted risk heatmap, planned and expert trajectories,
    for frames from several scenario types (frames of the run's label cache, training routes included)."""
    import torch
    from drif.agents.drif_agent import DRiFAgent
    from drif.collect import read_manifest
    from drif.dataset import CachedFrames
    art = _run_artifacts(run)
    agent = DRiFAgent(art["ckpt"])
    frames = CachedFrames(art["labels"])
    man = read_manifest(art["dataset"])
    from drif.collect import load_shard
    scen = []
    for entry in man["shards"]:
        scen += [r["scenario"] for r in load_shard(art["dataset"], entry, verify=False)["routes"]]
    starts = np.concatenate([[0], np.cumsum(frames.meta["routes"])])
    types = types or ["CutIn", "HardBrake", "OnRampMerge", "RedLightRunner", "RoundaboutYield", "StoppedVehicle"]
    picks = []
    for t_ in types:
        ks = [k for k, s in enumerate(scen) if s == t_][:per_type]
        for k in ks:
            picks.append((t_, int((starts[k] + starts[k + 1]) // 2)))
    if not picks:
        raise SystemExit("drif.figures: none of the scenario types is in the dataset")
    g = frames.grid
    ext = (g.y_min, g.y_max, g.x_min, g.x_max)
    fig, axes = plt.subplots(2, len(picks), figsize=(3.0 * len(picks), 8.5), squeeze=False)
    for c, (t_, i) in enumerate(picks):
        x = frames[i]
        with torch.no_grad():
            o = agent.model(torch.tensor(x["bev"][None]), torch.tensor(x["ego"][None]),
                            outputs={"plan", "risk"})
        axes[0, c].imshow(bev_image(x["bev"], x["static"]), extent=ext)
        axes[0, c].set_title(t_, fontsize=9)
        ax = axes[1, c]
        if "risk" in o:
            r = o["risk"][0].numpy()
            ax.imshow(bev_image(x["bev"]) * 0.35, extent=ext)
            ax.imshow(r, extent=ext, cmap="inferno", alpha=0.75)
        else:
            ax.imshow(bev_image(x["bev"], x["static"]), extent=ext)
            ax.text(0, 60, "no risk head", color="w", ha="center")
        wp = o["waypoints"][0].numpy()
        for a in (axes[0, c], ax):
            a.plot(np.r_[0, x["waypoints"][:, 1]], np.r_[0, x["waypoints"][:, 0]], "-", c="lime", lw=2, label="expert")
            a.plot(np.r_[0, wp[:, 1]], np.r_[0, wp[:, 0]], "--", c="cyan", lw=2, label="planned")
            if "path" in o:                       # TF++'s path checkpoints, which the controller steers along
                pa = o["path"][0].numpy()
                a.plot(np.r_[0, pa[:, 1]], np.r_[0, pa[:, 0]], ":", c="magenta", lw=2, label="planned path")
            a.set_xticks([])
            a.set_yticks([])
    axes[0, 0].legend(fontsize=7, loc="lower left")
    axes[0, 0].set_ylabel("BEV input")
    axes[1, 0].set_ylabel("predicted risk field")
    fig.tight_layout()
    return save_figure(fig, out, 100)


def draw_animation(run: str, scenario: str, out: str, max_frames: int = 60, every: int = 4) -> str:
    """A closed-loop GIF of one route of ``scenario``: BEV input with the risk overlay and the plan."""
    import torch
    from PIL import Image
    from drif.agents.drif_agent import DRiFAgent
    from drif.control import Controller
    from drif.sim.env import DrifEnv
    from drif.sim.routes import make_suite
    art = _run_artifacts(run, caches=False)
    agent = DRiFAgent(art["ckpt"], outputs=("plan", "risk"))
    route = make_suite(2024, 220, scenarios=[scenario])[0]
    env = DrifEnv(config={"route": route, "sensor": agent.sensor})
    agent.reset(route)
    ctl = Controller()
    obs, done, imgs = env.initial_obs, False, []
    g = agent.sensor["grid"]
    ext = (g.y_min, g.y_max, g.x_min, g.x_max)
    k = 0
    while not done and len(imgs) < max_frames:
        o = agent.act(obs)
        if k % every == 0:
            fig, ax = plt.subplots(figsize=(2.4, 3.6), dpi=70)
            ax.imshow(bev_image(obs["bev"]), extent=ext)
            if "risk" in agent.last:
                ax.imshow(agent.last["risk"], extent=ext, cmap="inferno", alpha=0.55)
            wp = o["waypoints"]
            ax.plot(np.r_[0, wp[:, 1]], np.r_[0, wp[:, 0]], "-", c="cyan", lw=2)
            if "path" in o:
                ax.plot(np.r_[0, o["path"][:, 1]], np.r_[0, o["path"][:, 0]], ":", c="magenta", lw=2)
            ax.set_xlim(ext[0], ext[1])
            ax.set_ylim(ext[2], ext[3])
            ax.set_title(f"{scenario}  t={env.t:4.1f}s  v={env.vehicle.speed:4.1f}", fontsize=8)
            ax.set_xticks([])
            ax.set_yticks([])
            fig.tight_layout()
            fig.canvas.draw()
            imgs.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3]).quantize(32, dither=Image.Dither.NONE))
            plt.close(fig)
        obs, _, done, _, _ = env.step(ctl(o["waypoints"], env.vehicle.speed, o["target_speed"], o.get("path")))
        k += 1
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    tmp = out + ".tmp.gif"
    imgs[0].save(tmp, save_all=True, append_images=imgs[1:], duration=100 * every, loop=0, optimize=True)
    os.replace(tmp, out)
    return out


ABILITY_SCENARIOS = {"Merge": "OnRampMerge", "Overtake": "StoppedVehicle", "EmgBrake": "HardBrake",
                     "GiveWay": "EmergencyVehicle", "TSign": "SignalizedJunction"}


def main(argv=None):
    from drif.collect import CollectConfig, collect, dataset_id
    from drif.dataset import FrameConfig, ShardDataset
    from drif.config import DataConfig
    ap = argparse.ArgumentParser(prog="python -m drif.figures")
    sub = ap.add_subparsers(dest="what", required=True)
    lg = sub.add_parser("label_generation", help="the pairwise label-generation figure for one frame")
    lg.add_argument("--dataset", help="a collected dataset folder (default: collect one route of --scenario)")
    lg.add_argument("--scenario", default="CutIn")
    lg.add_argument("--frame", type=int, default=None,
                    help="frame index (default: the frame, of every 5th, with the most R1+R2 candidates)")
    lg.add_argument("--cache", default="cache/datasets")
    lg.add_argument("--out", default="results/figures/label_generation.png")
    lg.add_argument("--waypoint-dt", type=float, default=DataConfig().waypoint_dt,
                    help="seconds between the risk labels' future steps (default: the schema's data.waypoint_dt)")
    rf = sub.add_parser("risk_fields", help="qualitative risk fields of a trained run (the paper's Fig. 4)")
    rf.add_argument("--run", default="results/runs/drif/seed_0")
    rf.add_argument("--out", default="results/figures/risk_fields.png")
    an = sub.add_parser("animation", help="closed-loop GIFs with the risk overlay, one route per ability")
    an.add_argument("--run", default="results/runs/drif/seed_0")
    an.add_argument("--abilities", nargs="*", default=list(ABILITY_SCENARIOS))
    an.add_argument("--out-dir", default="results/figures")
    a = ap.parse_args(argv)
    if a.what == "risk_fields":
        print(draw_risk_fields(a.run, a.out))
        return
    if a.what == "animation":
        for ab in a.abilities:
            print(draw_animation(a.run, ABILITY_SCENARIOS[ab], os.path.join(a.out_dir, f"closed_loop_{ab}.gif")))
        return
    root = a.dataset
    if root is None:
        cfg = CollectConfig(n_routes=1, stride=2, scenarios=(a.scenario,), workers=1)
        collect(cfg, a.cache, progress=False)
        root = os.path.join(a.cache, dataset_id(cfg))
    ds = ShardDataset(root, FrameConfig(waypoint_dt=a.waypoint_dt))
    if a.frame is None:                 # the frame (of every 5th) with the most R1 + R2 candidates
        k = max(range(0, len(ds), 5), key=lambda i: int((ds[i]["risk"]["classes"] >= 2).sum()))
    else:
        k = a.frame
    if not 0 <= k < len(ds):
        raise SystemExit(f"drif.figures: --frame {k} is out of range: the dataset has {len(ds)} frames")
    print(draw_label_generation(ds[k], ds.cfg.grid, a.out))


if __name__ == "__main__":
    main()
