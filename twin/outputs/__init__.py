"""What a run leaves behind and what is made from it: the run log (``runlog``), metrics (``metrics``), plots
(``plots``, ``fault_plots``, ``reconfiguration_plots``, ``plot_style``) and videos, split into the OpenGL
back end (``gl``), the log replay (``replay``), cameras (``cameras``), overlay (``overlay``), the renderer
and its worker (``render``), encoding (``encoding``) and the gallery (``gallery``); and what a long command
shows while it works (``progress``: its phases, bars or lines on stderr).

Reads run directories; may import mujoco (rendering), matplotlib, OpenCV, pyarrow, ``controllers``,
``twin.scenario`` and ``twin.physics.scene`` (names of scene elements). Never imports the loop or the
runner.
"""
