"""The run's figures, drawn from its logs: the thesis's plots of a run (``figures``: Figs. 3.7–3.9 and the
motors), the fault and reconfiguration panels (``faults``, ``reconfiguration``) and the shared style
(``style``). The fire mission's own figures are ``twin.outputs.fire.plots``."""
