"""``twin serve``: a scenario run behind the lab's network interfaces, for ground stations outside the twin.

``natnet`` (OptiTrack's NatNet stream, served), ``command_link`` (the robots' UDP command ports),
``server`` (the loop's outside world and the clocks), ``served_run`` (``serve_scenario``,
the run itself) and ``cli`` (the command). Everything binds the loopback address unless told otherwise. Layouts
and clocks: ``docs/serve.md``.
"""
