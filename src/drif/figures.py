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
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    tmp = out + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, out)
    return out


def main(argv=None):
    from drif.collect import CollectConfig, collect, dataset_id
    from drif.dataset import FrameConfig, ShardDataset
    ap = argparse.ArgumentParser(prog="python -m drif.figures")
    sub = ap.add_subparsers(dest="what", required=True)
    lg = sub.add_parser("label_generation", help="the pairwise label-generation figure for one frame")
    lg.add_argument("--dataset", help="a collected dataset folder (default: collect one route of --scenario)")
    lg.add_argument("--scenario", default="CutIn")
    lg.add_argument("--frame", type=int, default=None,
                    help="frame index (default: the frame, of every 5th, with the most R1+R2 candidates)")
    lg.add_argument("--cache", default="cache/datasets")
    lg.add_argument("--out", default="results/figures/label_generation.png")
    a = ap.parse_args(argv)
    root = a.dataset
    if root is None:
        cfg = CollectConfig(n_routes=1, stride=2, scenarios=(a.scenario,), workers=1)
        collect(cfg, a.cache, progress=False)
        root = os.path.join(a.cache, dataset_id(cfg))
    ds = ShardDataset(root, FrameConfig())
    if a.frame is None:                 # the frame (of every 5th) with the most R1 + R2 candidates
        k = max(range(0, len(ds), 5), key=lambda i: int((ds[i]["risk"]["classes"] >= 2).sum()))
    else:
        k = a.frame
    if not 0 <= k < len(ds):
        raise SystemExit(f"drif.figures: --frame {k} is out of range: the dataset has {len(ds)} frames")
    print(draw_label_generation(ds[k], ds.cfg.grid, a.out))


if __name__ == "__main__":
    main()
