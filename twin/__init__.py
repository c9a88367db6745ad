"""The simulated world: the only package that imports mujoco. ``lab``, ``physics``, ``outputs`` and
``scenario`` hold the lab chain, the physics, what a run leaves behind and the scenario schema; at the top
are the CLI, the runner, the multi-rate loop, the scenario's ground station (``stations``) and the bench."""
