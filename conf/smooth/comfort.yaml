# @package agent.smooth
# The comfort limits chosen on a validation suite (results/comfort/README.md: bench.seed=7, 44
# routes, drif seeds 0-1; the highest mean Comfort within 1 DS of no limits): the acceleration
# command capped at 2.0 m/s^2 and moved by at most 3.0 m/s^3, inside Bench2Drive's bounds (2.40,
# 4.13) with a margin; a brake harder than -4.0 m/s^2 at once; rises of the target speed and the
# steering low-passed with time constants of 0.5 s and 0.2 s.
jerk_max: 3.0
accel_max: 2.0
brake_bypass: -4.0
rise_tau: 0.5
steer_tau: 0.2
