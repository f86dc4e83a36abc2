"""The opt-in comfort limits on a learned agent's control (agent.smooth, +smooth=<preset>): the
acceleration command is capped and jerk-limited, a hard brake bypasses the limit, a standing ego
ramps up from zero, a rising target speed and the steering are low-passed when asked, the limits
hold in closed loop, and absent they change nothing (not the controller, not a config hash, not
an evaluation key)."""
import numpy as np

from drif.agents.expert import Expert
from drif.control import Controller, SmoothConfig
from drif.evaluate import run_route
from drif.run import eval_key
from drif.scoring import route_comfort
from drif.sim.routes import make_suite

BOUNDS = {"jerk_max": 4.0, "accel_max": 2.4, "brake_bypass": -4.0}
WP = np.zeros((8, 2))                                 # the target speed is given: waypoints only steer


def _acc(action) -> float:                            # ContinuousAction back to m/s^2 (range [-8, 4])
    return (float(action[0]) + 1.0) / 2.0 * 12.0 - 8.0


def test_a_step_in_target_speed_ramps_at_the_jerk_bound_up_to_the_cap():
    raw, smooth = Controller(), Controller(smooth=SmoothConfig(**BOUNDS))
    assert _acc(raw(WP, 10.0, 15.0)) == 4.0           # unsmoothed: the PI's full 4 m/s^2 at once
    accs = [_acc(smooth(WP, 10.0, 15.0)) for _ in range(10)]
    assert np.allclose(accs[:6], [0.4, 0.8, 1.2, 1.6, 2.0, 2.4], atol=1e-5)   # 4 m/s^3 at 10 Hz
    assert np.allclose(accs[6:], 2.4, atol=1e-5)      # then the cap


def test_a_hard_brake_is_applied_at_once_and_a_mild_one_is_ramped():
    c = Controller(smooth=BOUNDS)                     # a dict works too (what the config hands over)
    assert np.isclose(_acc(c(WP, 20.0, 20.0)), 0.0, atol=1e-5)
    assert np.isclose(_acc(c(WP, 20.0, 19.0)), -0.4, atol=1e-5)      # the PI asks -2: ramped
    assert np.isclose(_acc(c(WP, 20.0, 0.0)), -8.0, atol=1e-5)       # asks -8 (< -4): at once
    assert np.isclose(_acc(c(WP, 20.0, 19.0)), -7.6, atol=1e-5)      # and out of it at the bound
    c.reset()
    assert c.acc == 0.0 and c.integral == 0.0


def test_a_standing_ego_starts_from_zero_not_from_its_last_brake():
    c = Controller(smooth=BOUNDS)
    for _ in range(3):
        c(WP, 0.0, 0.0)                               # standing: the controller holds a -2 brake
    assert c.acc < 0
    assert np.isclose(_acc(c(WP, 0.0, 5.0)), 0.4, atol=1e-5)         # first tick of the start


def test_a_rising_target_speed_is_low_passed_and_a_falling_one_passes_at_once():
    c = Controller(smooth={**BOUNDS, "rise_tau": 0.5})
    c(WP, 10.0, 10.0)
    assert c.v_t == 10.0                              # the first target passes as it is
    c(WP, 10.0, 16.0)
    assert np.isclose(c.v_t, 10.0 + 6.0 / 6.0)        # alpha = dt / (tau + dt) = 1/6
    c(WP, 10.0, 16.0)
    assert np.isclose(c.v_t, 11.0 + 5.0 / 6.0)
    c(WP, 10.0, 4.0)
    assert c.v_t == 4.0                               # a drop: at once, so no brake comes later
    c.reset()
    assert c.v_t is None


def test_the_steering_is_low_passed_when_asked():
    turn = np.stack([np.arange(1, 9) * 2.0, np.arange(1, 9) * 0.8], 1)    # a path bending right
    raw, lp = Controller(), Controller(smooth={**BOUNDS, "steer_tau": 0.2})
    want = float(raw(turn, 8.0, 8.0)[1])
    got = [float(lp(turn, 8.0, 8.0)[1]) for _ in range(30)]
    assert np.isclose(got[0], want / 3.0, atol=1e-6)  # alpha = 0.1 / 0.3
    assert np.all(np.diff(got) > 0) and np.isclose(got[-1], want, atol=1e-4)
    assert float(Controller(smooth=BOUNDS)(turn, 8.0, 8.0)[1]) == want   # steer_tau 0: untouched


def test_absent_limits_change_no_command_and_no_key():
    rng = np.random.default_rng(0)
    a, b = Controller(), Controller(smooth=None)
    for _ in range(50):
        v, vt = rng.uniform(0, 20, 2)
        wp = np.cumsum(rng.normal([2.0, 0.0], 0.3, (8, 2)), 0)
        assert np.array_equal(a(wp, v, vt), b(wp, v, vt))
    routes = [{"id": 1}]
    assert eval_key(routes, "drif", None, {"smooth": BOUNDS}) != eval_key(routes, "drif", None)


class JitteryExpert(Expert):
    """The expert with a target speed that jumps +-1 m/s every tick while it moves (as a learned
    planner's does)."""

    def __init__(self, smooth=None):
        super().__init__()
        self.smooth, self.k = smooth, 0

    def act(self, obs, privileged=None):
        out = dict(super().act(obs, privileged))
        self.k += 1
        base = out.get("target_speed")
        if base is None:
            base = Controller.speed_from_waypoints(np.asarray(out["waypoints"], float).reshape(-1, 2))
        out["target_speed"] = float(base) + (1.0 if self.k % 2 else -1.0) * (float(base) > 1.0)
        return out


def test_the_limits_hold_in_closed_loop_and_raise_comfort():
    route = [r for r in make_suite(2024, 220) if r["scenario"] == "HardBrake"][0]
    raw = run_route(route, JitteryExpert)
    smooth = run_route(route, lambda: JitteryExpert(BOUNDS))
    v = np.asarray(smooth["trace"]["speed"])
    acc = np.diff(v) / 0.1                            # the applied acceleration of each tick
    moving = (v[:-2] > 0.1) & (v[1:-1] > 0.1) & (v[2:] > 0.1)
    jump = np.abs(np.diff(acc)) > 0.4 + 1e-6
    assert acc.max() <= 2.4 + 1e-6                    # the cap
    assert not np.any(jump & moving & (acc[1:] > -4.0)), "a jerk above the bound without a hard brake"
    raw_acc = np.diff(np.asarray(raw["trace"]["speed"])) / 0.1
    assert np.abs(np.diff(raw_acc)).max() > 4.0       # the jitter did reach the unsmoothed control
    assert route_comfort(smooth["trace"]) > route_comfort(raw["trace"])
