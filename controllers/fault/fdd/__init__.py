"""Chapter-4 fault detection and diagnosis (thesis §4.1): ``kalman`` holds the thesis's filter and
detector (eqs. 4.16–4.33) and the augmented-state filter beside it, ``drive_model`` the robot's drive as
the filters model it, ``monitor`` the per-robot diagnosis with its gates (``MonitorParams``). Imports
numpy, scipy, filterpy and ``controllers``; never ``twin`` or ``mujoco``."""
