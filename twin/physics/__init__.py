"""Everything that builds, steps or queries MuJoCo: scene composition with MjSpec (``scene``), the physics
and the ideal kinematic plants behind one interface (``plant``), and the on-board range finder's rays
(``rangefinder``).

May import mujoco, numpy, ``controllers`` and ``twin.scenario`` (obstacle and robot placements).
"""
