"""The thesis's algorithms, in rooms by its chapters; each room's ``__init__`` says what it holds.

``qgv`` (the nominal robot, §2) and ``numerics`` are the ground floor; above them ``drive`` (§2.7, §4.1.1),
``tracking`` (§3.1–3.2), ``formation`` (§3.3–3.4, §5.1), ``aerial`` (§3.5), ``fault`` (§4) and
``reconfiguration`` (§5.2–5.3), and on top ``station``, what runs on the lab PC. A room imports only from
rooms below it (``tests/controllers/test_boundaries.py``). Imports numpy, scipy, osqp and filterpy (casadi
for the NMPC peer only); never ``twin`` or ``mujoco``."""
