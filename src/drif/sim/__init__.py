"""The closed-loop benchmark in highway-env: layouts, traffic, scenarios, routes, environment."""
from drif.sim.env import register as _register

_register()
