"""Running a scenario: the ground-station objects built from it (``stations``, ``plugins``), the multi-rate
loop that owns time (``loop``) and the runner that turns a validated scenario into a run directory
(``runner``)."""
