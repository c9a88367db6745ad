"""The thesis's algorithms, one module per algorithm, and the ground station that runs them (``station``).

Imports numpy, scipy, osqp and filterpy (casadi for the NMPC peer only); never ``twin`` or ``mujoco``
(``tests/controllers/test_boundaries.py``)."""
