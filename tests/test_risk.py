"""The pairwise risk-label generator on hand-built scenes with known answers."""
import dataclasses

import numpy as np

from drif.risk import RiskConfig, class_score, classify, compare, risk_labels, signatures

T = np.arange(1, 9) * 0.5
CFG = RiskConfig()


def ego_straight(v=10.0):
    return np.stack([v * T, np.zeros_like(T), np.zeros_like(T)], 1)


def agent(x0, y0, vx, vy):
    yaw = np.arctan2(vy, vx)
    return np.stack([x0 + vx * T, y0 + vy * T, np.full_like(T, yaw)], 1)


def test_crossing_conflict_point_outranks_an_empty_lane_point():
    ego = ego_straight()
    crosser = agent(20.0, -20.0, 0.0, 10.0)            # crosses y=0 at x=20 at t=2 s, with the ego
    pts = np.array([[20.0, 0.0], [30.0, -8.0]])        # the conflict point, an empty lane point
    phi = signatures(ego, crosser[None], np.array([[5.0, 2.0]]), pts, CFG)
    cls = classify(phi, CFG)
    assert cls[0] == 3 and cls[1] == 0                 # R1 overlap vs none
    y = compare(cls[[0]], cls[[1]], class_score(phi, cls)[[0]], class_score(phi, cls)[[1]], CFG.eps)
    assert y[0] == 1
    assert compare(cls[[1]], cls[[0]], 0 * phi[:1, 0], phi[:1, 0], CFG.eps)[0] == -1


def test_receding_agent_far_from_the_corridor_is_occupancy_only():
    ego = ego_straight()
    receding = agent(-10.0, 12.0, -10.0, 0.0)          # behind, next road over, driving away
    pt = receding[3, :2][None]
    phi = signatures(ego, receding[None], np.array([[5.0, 2.0]]), pt, CFG)
    assert classify(phi, CFG)[0] == 1                  # R3
    assert phi[0, 0] < 1e-3 and phi[0, 1] < 1e-3


def test_a_tie_within_eps_gives_zero():
    ego = ego_straight()
    a = agent(-10.0, 12.0, -10.0, 0.0)
    b = agent(-10.0, -12.0, -10.0, 0.0)                # the mirror image: same scores
    pts = np.array([a[3, :2], b[3, :2]])
    phi = signatures(ego, np.stack([a, b]), np.array([[5.0, 2.0]] * 2), pts, CFG)
    cls = classify(phi, CFG)
    sc = class_score(phi, cls)
    assert cls[0] == cls[1] == 1 and abs(sc[0] - sc[1]) < CFG.eps
    assert compare(cls[[0]], cls[[1]], sc[[0]], sc[[1]], CFG.eps)[0] == 0
    assert compare(np.array([0]), np.array([0]), np.array([0.0]), np.array([0.0]), CFG.eps)[0] == 0


def test_switching_r1_off_changes_exactly_the_labels_it_should():
    rng = np.random.default_rng(3)
    ego = ego_straight()
    agents = np.stack([agent(20.0, -20.0, 0.0, 10.0), agent(40.0, 0.0, 2.0, 0.0), agent(-10, 12, -10, 0)])
    sizes = np.array([[5.0, 2.0]] * 3)
    pts = np.stack([rng.uniform(-16, 64, 400), rng.uniform(-24, 24, 400)], 1)
    pts[:20] = ego[rng.integers(8, size=20), :2] + rng.normal(0, 1, (20, 2))
    phi = signatures(ego, agents, sizes, pts, CFG)
    full = classify(phi, CFG)
    no_r1 = classify(phi, dataclasses.replace(CFG, sources=("R2", "R3")))
    assert (full == 3).any(), "the scene must contain R1 points"
    changed = full != no_r1
    assert np.array_equal(changed, full == 3)          # only former R1 points change class
    expected = np.where(phi[:, 1] >= CFG.thresholds[1], 2, np.where(phi[:, 2] >= CFG.thresholds[2], 1, 0))
    assert np.array_equal(no_r1[changed], expected[changed])
    r1 = np.flatnonzero(changed)
    pairs = np.concatenate([rng.integers(400, size=(2000, 2)),
                            np.stack(np.meshgrid(r1, np.arange(400)), -1).reshape(-1, 2)])
    y_full = compare(full[pairs[:, 0]], full[pairs[:, 1]], class_score(phi, full)[pairs[:, 0]],
                     class_score(phi, full)[pairs[:, 1]], CFG.eps)
    y_off = compare(no_r1[pairs[:, 0]], no_r1[pairs[:, 1]], class_score(phi, no_r1)[pairs[:, 0]],
                    class_score(phi, no_r1)[pairs[:, 1]], CFG.eps)
    touched = changed[pairs[:, 0]] | changed[pairs[:, 1]]
    assert (y_full != y_off).any()
    assert np.array_equal(y_full[~touched], y_off[~touched])


def test_generator_outputs_and_sampling_mix():
    rng = np.random.default_rng(0)
    ego = ego_straight()
    agents = np.stack([agent(20.0, -20.0, 0.0, 10.0), agent(30.0, 3.6, 8.0, 0.0)])
    lanes = [np.stack([np.linspace(-16, 64, 81), np.full(81, y)], 1) for y in (0.0, 3.6)]
    out = risk_labels(ego, agents, np.array([[5.0, 2.0]] * 2), lanes, cfg=CFG, rng=rng)
    assert out["points"].shape == (300, 2) and out["phi"].shape == (300, 3)
    assert out["pairs"].shape == (1000, 2) and set(np.unique(out["labels"])) <= {-1, 0, 1}
    assert (out["pairs"][:, 0] != out["pairs"][:, 1]).all()
    assert (out["sources"] == 4).sum() >= 150           # half uniform over reachable lanes (+ off-grid guided)
    assert len(np.unique(out["classes"])) >= 3
    again = risk_labels(ego, agents, np.array([[5.0, 2.0]] * 2), lanes, cfg=CFG, rng=np.random.default_rng(0))
    assert np.array_equal(again["labels"], out["labels"])
    assert np.allclose(out["scalar"], out["phi"] @ np.array([1.0, 0.5, 0.25]))


def _signatures_direct(ego, agents, sizes, pts, cfg):
    """The module docstring's scores as written: every product over points x agents x times,
    then the max (the arithmetic ``signatures`` did before it took the max over agents first)."""
    from drif.risk import _kernel, _speeds
    t = np.asarray(cfg.times, float)
    px, py = pts[:, 0].astype(np.float32), pts[:, 1].astype(np.float32)
    E = _kernel(px[:, None], py[:, None], ego, np.broadcast_to(np.asarray(cfg.ego_size, float), ego.shape[:-1] + (2,)),
                _speeds(ego, t), cfg)                                               # M, T
    sz = np.broadcast_to(sizes[:, None, :], agents.shape[:-1] + (2,))
    K = _kernel(px[:, None, None], py[:, None, None], agents, sz, _speeds(agents, t), cfg)   # M, N, T
    s1 = (E[:, None, :] * K).max(axis=(1, 2))
    w = np.exp(-np.abs(t[:, None] - t[None, :]) / cfg.tau_c)
    ew = (E[:, :, None] * w[None]).max(axis=1)
    s2 = (K * ew[:, None, :]).max(axis=(1, 2))
    s3 = (K * np.exp(-t / cfg.tau_o)).max(axis=(1, 2))
    return np.stack([s1, s2, s3], axis=1)


def test_signatures_equal_the_direct_products_bit_for_bit():
    """signatures takes the max over agents before the products (a product with a factor >= 0 is
    monotone) and lays the fields out points last: neither may change a bit of any score, or
    label caches built before would differ from the ones built now."""
    rng = np.random.default_rng(7)
    for n in (1, 2, 9, 24):
        for rep in range(6):
            v, hd = rng.uniform(0, 25, n), rng.uniform(-np.pi, np.pi, n)
            x0, y0 = rng.uniform(-20, 70, n), rng.uniform(-25, 25, n)
            A = np.stack([x0[:, None] + (v * np.cos(hd))[:, None] * T, y0[:, None] + (v * np.sin(hd))[:, None] * T,
                          np.repeat(hd[:, None], len(T), 1)], -1)
            if rep == 0:
                A[:, :, :2] = A[:, :1, :2]                         # standing agents
            ego = ego_straight(rng.uniform(0, 15)) if rep != 1 else np.zeros((len(T), 3))
            sizes = np.stack([rng.uniform(3, 12, n), rng.uniform(1.5, 3, n)], 1)
            pts = np.stack([rng.uniform(-16, 64, 300), rng.uniform(-24, 24, 300)], 1)
            got = signatures(ego, A, sizes, pts, CFG)
            want = _signatures_direct(ego, A, sizes, pts, CFG)
            assert got.dtype == want.dtype and np.array_equal(got, want), (n, rep)
