"""The shipped configs: ``mechanisms/`` (one YAML per mechanism) and ``params/`` (ROS parameter
files). In the wheel this directory is the package ``cableloop_config`` (pyproject ``package-dir``),
so the repository keeps one copy; code finds it through :mod:`cableloop_sim.shipped`
(``importlib.resources``). ``cableloop config list`` / ``cableloop config show NAME`` print them."""
