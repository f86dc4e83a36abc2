"""The shared controller: ego-frame waypoints (+ optional target speed and path) -> highway-env action.

Lateral: pure pursuit on the waypoint polyline, or on the path checkpoints when the agent gives
them (TF++: a path spaced in metres stays long while the ego stands or creeps, where time-spaced
waypoints bunch at the ego and pure pursuit aims a metre away, or not at all). Longitudinal: PI
control of speed, with a full-brake mode near standstill. Expert and learned agents drive
through this same controller, so they are judged by the same actuation (TF++ style).

``SmoothConfig`` (``agent.smooth``, ``+smooth=<preset>``; off by default) adds comfort limits to a
learned agent's control: the acceleration is capped and may change by at most a jerk bound per
second, except that a brake harder than ``brake_bypass`` is applied at once; optionally a rise of
the target speed is low-passed (a drop passes at once, so it never brakes later) and so is the
steering.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

WAYPOINT_DT = 0.5      # seconds between waypoints


@dataclass
class ControllerConfig:
    kp: float = 2.0
    ki: float = 0.1
    a_min: float = -8.0
    a_max: float = 4.0
    steer_max: float = 0.7
    lookahead_gain: float = 0.6      # seconds
    lookahead_min: float = 3.0
    wheelbase: float = 5.0           # highway-env vehicles steer about their centre, L = 5 m
    stop_speed: float = 0.3


@dataclass
class SmoothConfig:
    """Comfort limits on a learned agent's control (``Controller(smooth=...)``). The release from a
    bypassed brake is jerk-limited like any other change: out of -8 m/s^2 at 3 m/s^3 it takes 2.7 s."""
    jerk_max: float = 4.0            # m/s^3: the acceleration command moves at most jerk_max * dt a tick
    accel_max: float = 2.4           # m/s^2: cap on the acceleration command
    brake_bypass: float = -4.0       # m/s^2: a harder brake than this is applied at once (no jerk limit)
    rise_tau: float = 0.0            # s: a rising target speed passes a first-order low-pass of this time
                                     # constant, a falling one passes at once (0: off)
    steer_tau: float = 0.0           # s: the steering command's first-order low-pass (0: off)


class Controller:
    def __init__(self, cfg: ControllerConfig | None = None, dt: float = 0.1, smooth: SmoothConfig | dict | None = None):
        self.cfg = cfg or ControllerConfig()
        self.dt = dt
        self.smooth = SmoothConfig(**smooth) if isinstance(smooth, dict) else smooth
        self.reset()

    def reset(self) -> None:
        self.integral = 0.0
        self.acc = 0.0               # the last acceleration command (the jerk limit's state)
        self.v_t = None              # the low-passed target speed (rise_tau's state)
        self.steer = 0.0             # the low-passed steering (steer_tau's state)

    def _target(self, v_t: float) -> float:
        tau = self.smooth.rise_tau
        if tau > 0:
            prev = v_t if self.v_t is None else self.v_t
            v_t = v_t if v_t <= prev else prev + self.dt / (tau + self.dt) * (v_t - prev)
            self.v_t = v_t
        return v_t

    def _steered(self, steer: float) -> float:
        tau = self.smooth.steer_tau
        if tau > 0:
            steer = self.steer + self.dt / (tau + self.dt) * (steer - self.steer)
            self.steer = steer
        return steer

    def _smoothed(self, acc: float, speed: float) -> float:
        s = self.smooth
        acc = min(acc, s.accel_max)
        if acc > s.brake_bypass:
            prev = self.acc if speed > 0.05 else max(self.acc, 0.0)   # standing: no deceleration to ramp out of
            step = s.jerk_max * self.dt
            acc = float(np.clip(acc, prev - step, prev + step))
        self.acc = acc
        return acc

    @staticmethod
    def speed_from_waypoints(wp: np.ndarray) -> float:
        pts = np.vstack([[0.0, 0.0], wp[:2]])
        return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).mean() / WAYPOINT_DT)

    def __call__(self, waypoints, speed: float, target_speed: float | None = None, path=None) -> np.ndarray:
        c = self.cfg
        wp = np.asarray(waypoints, float).reshape(-1, 2)
        v_t = self.speed_from_waypoints(wp) if target_speed is None else float(target_speed)
        if self.smooth is not None:
            v_t = self._target(v_t)
        # longitudinal
        err = v_t - speed
        if v_t < c.stop_speed and speed < 2.0:
            acc = c.a_min if speed > 0.05 else -2.0
            self.integral = 0.0
        else:
            self.integral = float(np.clip(self.integral + err * self.dt, -2.0, 2.0))
            acc = c.kp * err + c.ki * self.integral
        acc = float(np.clip(acc, c.a_min, c.a_max))
        if self.smooth is not None:
            acc = self._smoothed(acc, speed)
        # lateral: aim point at the look-ahead distance along the polyline
        ld = max(c.lookahead_min, c.lookahead_gain * speed)
        poly = np.vstack([[0.0, 0.0], wp if path is None else np.asarray(path, float).reshape(-1, 2)])
        seg = np.linalg.norm(np.diff(poly, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        if cum[-1] < 1.0:
            steer = 0.0
        else:
            s = min(ld, cum[-1])
            x = np.interp(s, cum, poly[:, 0])
            y = np.interp(s, cum, poly[:, 1])
            alpha = np.arctan2(y, x)
            d = max(np.hypot(x, y), 1e-3)
            steer = float(np.arctan2(2.0 * c.wheelbase * np.sin(alpha), d))
        if self.smooth is not None:
            steer = self._steered(steer)
        steer = float(np.clip(steer, -c.steer_max, c.steer_max))
        # to highway-env ContinuousAction in [-1, 1] (acceleration_range [a_min, a_max])
        a_n = 2.0 * (acc - c.a_min) / (c.a_max - c.a_min) - 1.0
        s_n = steer / c.steer_max
        return np.array([a_n, s_n], dtype=np.float32)
