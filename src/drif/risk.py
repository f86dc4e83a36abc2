"""The pairwise risk-label generator: the paper's "Relative Supervision" as a pure function.

``risk_labels(ego_future, agent_futures, agent_sizes, lanes, candidates, cfg, rng)`` takes
arrays only, so anyone can label a scene built by hand:

* ``ego_future``    (T, 3)  ego poses x, y, yaw at the T future times ``cfg.times`` (ego frame)
* ``agent_futures`` (N, T, 3) the agents' poses at the same times (ground truth)
* ``agent_sizes``   (N, 2)  length, width
* ``lanes``         list of (K_i, 2) centerlines of the lanes reachable on the route, plus ``lane_width``
* ``candidates``    (M, 2) BEV points (or None: sampled here, half strategy-guided, half uniform)

and returns signatures ``phi`` (M, 3), classes (M,) in {0 none, 1 R3, 2 R2, 3 R1}, pairs (P, 2),
labels (P,) in {+1, 0, -1} and the handcrafted scalar score (M,) for the absolute ablation.

Risk signature (all scores in [0, 1]). Each agent j at time t is a driving-safety-field source
(Wang et al. 2015, 2016: field strength decays with distance and is stretched along the motion
by ``exp(k_v v cos(theta))``). We use its Gaussian form in the agent's frame::

    K_j(x, t) = exp(-1/2 [ (d_lon / sigma_lon)^2 + (d_lat / sigma_lat)^2 ]),
    sigma_lon = L_j / 2 + m + k_v * v_j * dt_eff    (on the side the agent moves to; L_j/2 + m behind)
    sigma_lat = W_j / 2 + m

and the ego's reach ``E(x, t)`` the same way around the ego's future pose. Then

    s1(x) = max_{j,t} E(x, t) K_j(x, t)                                  overlap: same-time conflict
    s2(x) = max_{j,t,t'} E(x, t) K_j(x, t') exp(-|t - t'| / tau_c)       corridor: cross-time conflict
    s3(x) = max_{j,t'} K_j(x, t') exp(-t' / tau_o)                       occupancy: any agent's future

Thresholds follow the field's safety levels: a point is inside the "danger" level of a source
when it is within one standard deviation on both axes, where a single kernel reads
``exp(-1/2 * 2) = e^-1``. So ``tau_1 = tau_2 = e^-1 * e^-1 = e^-2`` for the products of two
kernels (both ego and agent within one sigma) and ``tau_3 = e^-1``. Class = the first of R1, R2,
R3 whose score passes its threshold (R1 > R2 > R3 > none). A class switched off by
``cfg.sources`` counts as none. Comparator: different classes -> the higher class is riskier;
same class -> ``y = sign(s_c(i) - s_c(j))`` if ``|s_c(i) - s_c(j)| > eps`` else 0, with s_c the
class's own score (none-none pairs are ties). The scalar score for absolute supervision is
``r = s1 + s2 / 2 + s3 / 4`` (over the enabled sources).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

E_1 = float(np.exp(-1.0))
E_2 = float(np.exp(-2.0))


@dataclass
class RiskConfig:
    times: tuple = tuple(np.arange(1, 9) * 0.5)   # s, future times of the poses
    sources: tuple = ("R1", "R2", "R3")
    n_candidates: int = 300
    guided_fraction: float = 0.5
    n_pairs: int = 1000
    eps: float = 0.05
    margin: float = 0.5           # m added to half extents
    k_v: float = 0.5              # s, motion stretch of the field (DSF velocity term)
    tau_c: float = 1.5            # s, corridor time discount
    tau_o: float = 4.0            # s, occupancy time discount
    thresholds: tuple = (E_2, E_2, E_1)
    lane_width: float = 3.6
    extent: tuple = (-16.0, 64.0, -24.0, 24.0)   # x_min, x_max, y_min, y_max (ego frame)
    ego_size: tuple = (5.0, 2.0)


CLASS_NAMES = ("none", "R3", "R2", "R1")


def _kernel(px, py, poses, sizes, speeds, cfg: RiskConfig):
    """Field strength of boxes at ``poses`` (..., 3) with sizes (..., 2) and speeds (...) at the
    points ``px``, ``py``: float32 arrays shaped to broadcast against ``poses[..., 0]`` (the
    caller places the points' axis). Computed in float32 with in-place operations (it is the
    generator's hot loop)."""
    f = np.float32
    poses, sizes, speeds = poses.astype(f), sizes.astype(f), np.asarray(speeds, f)
    dx = px - poses[..., 0]
    dy = py - poses[..., 1]
    c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])
    lon = dx * c
    lat = dy * s
    lon += lat                                   # lon = dx c + dy s
    lat = np.multiply(dy, c, out=dy)
    lat -= np.multiply(dx, s, out=dx)            # lat = dy c - dx s
    half_l = sizes[..., 0] / 2 + f(cfg.margin)
    # float32 already (a Python float over float32 arrays): no copy
    inv_lon = np.where(lon > 0, 1.0 / (half_l + f(cfg.k_v) * speeds), 1.0 / half_l).astype(f, copy=False)
    inv_lat = 1.0 / (sizes[..., 1] / 2 + f(cfg.margin))
    lon *= inv_lon
    lat *= inv_lat
    lon *= lon
    lat *= lat
    lon += lat
    lon *= f(-0.5)
    return np.exp(lon, out=lon)


def _speeds(traj: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Speed along (…, T, 3) trajectories from finite differences (first step from t=0 origin-free)."""
    d = np.linalg.norm(np.diff(traj[..., :2], axis=-2), axis=-1) / np.diff(times)
    return np.concatenate([d[..., :1], d], axis=-1)


def signatures(ego_future, agent_futures, agent_sizes, points, cfg: RiskConfig) -> np.ndarray:
    """phi = [s1, s2, s3] for each point (M, 3). The fields are laid out points last, (T, M) for
    the ego and (N, T, M) for the agents, so numpy's inner loops run over the M points and the
    maxima over agents and times run over outer axes."""
    t = np.asarray(cfg.times, float)
    pts = np.asarray(points, float).reshape(-1, 2)
    px, py = pts[:, 0].astype(np.float32), pts[:, 1].astype(np.float32)
    ego = np.asarray(ego_future, float)
    E = _kernel(px, py, ego[:, None], np.broadcast_to(np.asarray(cfg.ego_size, float), (len(ego), 1, 2)),
                _speeds(ego, t)[:, None], cfg)                            # T, M
    A = np.asarray(agent_futures, float)
    if A.size == 0:
        return np.zeros((len(pts), 3))
    sizes = np.broadcast_to(np.asarray(agent_sizes, float)[:, None, None, :], A.shape[:-1] + (1, 2))
    K = _kernel(px, py, A[:, :, None], sizes, _speeds(A, t)[..., None], cfg).max(axis=0)   # T, M: max_j K_j(x, t)
    # Each score is a max over agents j of K_j times a factor >= 0 that does not depend on j, and
    # a rounded product is monotone in K_j for such a factor, so the max over j is taken first:
    # the same values (bit for bit) as the products over (M, N, T), on N times fewer elements.
    s1 = (E * K).max(axis=0)
    w = np.exp(-np.abs(t[:, None] - t[None, :]) / cfg.tau_c)              # T, T'
    ew = (E[:, None, :] * w[:, :, None]).max(axis=0)                       # T', M: max_t E(x,t) w(t,t')
    s2 = (K * ew).max(axis=0)
    s3 = (K * np.exp(-t / cfg.tau_o)[:, None]).max(axis=0)
    return np.stack([s1, s2, s3], axis=1)


def classify(phi: np.ndarray, cfg: RiskConfig) -> np.ndarray:
    """0 none, 1 R3, 2 R2, 3 R1; disabled sources count as none."""
    cls = np.zeros(len(phi), np.int64)
    on = {"R1": 3, "R2": 2, "R3": 1}
    for name, col, thr in (("R3", 2, cfg.thresholds[2]), ("R2", 1, cfg.thresholds[1]), ("R1", 0, cfg.thresholds[0])):
        if name in cfg.sources:
            cls = np.where(phi[:, col] >= thr, on[name], cls)
    return cls


def class_score(phi: np.ndarray, cls: np.ndarray) -> np.ndarray:
    """The score the comparator uses inside a class: s1 for R1, s2 for R2, s3 for R3, 0 for none."""
    col = np.array([0, 2, 1, 0])[cls]
    return np.where(cls > 0, phi[np.arange(len(phi)), col], 0.0)


def compare(cls_i, cls_j, sc_i, sc_j, eps: float) -> np.ndarray:
    """y in {+1, 0, -1}: class priority first, then the class score against eps."""
    y = np.sign(cls_i - cls_j).astype(np.int64)
    diff = sc_i - sc_j
    same = cls_i == cls_j
    y_same = np.where(diff > eps, 1, np.where(diff < -eps, -1, 0))
    return np.where(same, y_same, y)


def scalar_score(phi: np.ndarray, cfg: RiskConfig) -> np.ndarray:
    w = np.array([1.0 if "R1" in cfg.sources else 0.0, 0.5 if "R2" in cfg.sources else 0.0,
                  0.25 if "R3" in cfg.sources else 0.0])
    return phi @ w


def sample_candidates(ego_future, agent_futures, lanes, cfg: RiskConfig, rng) -> tuple[np.ndarray, np.ndarray]:
    """Half strategy-guided (ego future, agents' futures, conflict regions, reachable lane points
    ahead), half uniform over the reachable lanes. Returns points (M, 2) and source ids (M,):
    0 ego future, 1 agent futures, 2 conflict regions, 3 route-reachable, 4 uniform."""
    m = cfg.n_candidates
    n_g = int(round(m * cfg.guided_fraction))
    x0, x1, y0, y1 = cfg.extent
    lane_pts = [np.asarray(l, float) for l in lanes if len(l) >= 2]
    lane_pts = [l[(l[:, 0] > x0) & (l[:, 0] < x1) & (l[:, 1] > y0) & (l[:, 1] < y1)] for l in lane_pts]
    lane_pts = [l for l in lane_pts if len(l)]
    allp = np.concatenate(lane_pts) if lane_pts else np.zeros((1, 2))

    def on_lanes(k, ahead_only=False):
        base = allp[allp[:, 0] > 0] if ahead_only and (allp[:, 0] > 0).any() else allp
        idx = rng.integers(len(base), size=k)
        jit = rng.uniform(-cfg.lane_width / 2, cfg.lane_width / 2, size=(k, 2))
        return base[idx] + jit

    ego = np.asarray(ego_future, float)[:, :2]
    A = np.asarray(agent_futures, float).reshape(-1, np.asarray(ego_future).shape[0], 3)[..., :2]
    per = np.full(4, n_g // 4)
    per[: n_g - per.sum()] += 1
    pts, src = [], []
    pts.append(ego[rng.integers(len(ego), size=per[0])] + rng.normal(0, 1.0, (per[0], 2)))
    src += [0] * per[0]
    if len(A):
        flat = A.reshape(-1, 2)
        pts.append(flat[rng.integers(len(flat), size=per[1])] + rng.normal(0, 1.0, (per[1], 2)))
        d = np.linalg.norm(flat[:, None] - ego[None], axis=-1)
        close = np.argsort(d.min(axis=1))[: max(1, len(flat) // 4)]
        j = np.argmin(d[close], axis=1)
        mid = 0.5 * (flat[close] + ego[j])
        pts.append(mid[rng.integers(len(mid), size=per[2])] + rng.normal(0, 1.5, (per[2], 2)))
    else:
        pts.append(on_lanes(per[1] + per[2]))
    src += [1] * per[1] + [2] * per[2]
    pts.append(on_lanes(per[3], ahead_only=True))
    src += [3] * per[3]
    pts.append(on_lanes(m - n_g))
    src += [4] * (m - n_g)
    p = np.concatenate(pts)
    src = np.asarray(src, np.int64)
    out = (p[:, 0] < x0) | (p[:, 0] > x1) | (p[:, 1] < y0) | (p[:, 1] > y1)
    if out.any():                       # guided points off the grid: uniform lane points instead
        p[out] = on_lanes(int(out.sum()))
        src[out] = 4
    p[:, 0] = np.clip(p[:, 0], x0, x1)
    p[:, 1] = np.clip(p[:, 1], y0, y1)
    return p, src


def sample_pairs(cls: np.ndarray, src: np.ndarray, n_pairs: int, rng, tries: int = 8) -> np.ndarray:
    """Pairs across classes and sources rather than all pairs: half drawn across classes (when
    there are two), a quarter across candidate sources, a quarter at random (vectorised
    rejection sampling). Returns (P, 2) with i != j."""
    m = len(cls)
    i = rng.integers(m, size=n_pairs)
    j = rng.integers(m, size=n_pairs)
    n_cross, n_src = n_pairs // 2, n_pairs // 4
    for key, sl in ((cls, slice(0, n_cross)), (src, slice(n_cross, n_cross + n_src))):
        if len(np.unique(key)) < 2:
            continue
        ii, jj = i[sl], j[sl]
        for _ in range(tries):
            bad = key[jj] == key[ii]
            if not bad.any():
                break
            jj[bad] = rng.integers(m, size=int(bad.sum()))
        j[sl] = jj
    same = i == j
    j[same] = (j[same] + 1) % m
    return np.stack([i, j], axis=1)


def risk_labels(ego_future, agent_futures, agent_sizes, lanes, candidates=None, cfg: RiskConfig | None = None,
                rng=None) -> dict:
    """Label one frame. See the module docstring for the inputs and the rules."""
    cfg = cfg or RiskConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    if candidates is None:
        candidates, src = sample_candidates(ego_future, agent_futures, lanes, cfg, rng)
    else:
        candidates = np.asarray(candidates, float).reshape(-1, 2)
        src = np.zeros(len(candidates), np.int64)
    phi = signatures(ego_future, agent_futures, agent_sizes, candidates, cfg)
    cls = classify(phi, cfg)
    sc = class_score(phi, cls)
    pairs = sample_pairs(cls, src, cfg.n_pairs, rng)
    y = compare(cls[pairs[:, 0]], cls[pairs[:, 1]], sc[pairs[:, 0]], sc[pairs[:, 1]], cfg.eps)
    return {"points": candidates, "sources": src, "phi": phi, "classes": cls, "pairs": pairs,
            "labels": y, "scalar": scalar_score(phi, cfg)}
