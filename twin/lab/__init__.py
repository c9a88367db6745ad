"""The lab-chain blocks that need no MuJoCo: the OptiTrack (``mocap``), the radio and team links
(``radio``), the robot's motor driver with its faults (``motor_driver``), the wheel encoders
(``encoders``) and the per-component random streams (``rng``).

May import numpy and ``controllers`` (the contract types and the nominal robot); never mujoco, and nothing
else of ``twin``.
"""
