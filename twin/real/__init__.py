"""Where the twin meets the real lab: its network interfaces and its logs.

- ``serve``: the lab's network interfaces served by the twin (OptiTrack's NatNet stream, the robots' UDP
  command link, a live view), so a user's own ground station drives simulated robots (``twin serve``);
- ``formats``: real lab logs read into the twin's run-directory format (``twin import``: Motive CSV,
  QUARC MAT, plain CSV, MCAP);
- ``compare``: the gap between two runs (``twin compare``: time offset, planar alignment, trajectory
  errors, path shape, drive residuals, per phase);
- ``mcap_export``: a run written as an MCAP file for Foxglove, Lichtblick and PlotJuggler (``twin export``);
- ``lab_export``: a run written as the lab logs it, a Motive take and a QUARC MAT file (``twin export``);
- ``identify``: the robot's hardware fitted from its logs (``twin identify``).
"""
