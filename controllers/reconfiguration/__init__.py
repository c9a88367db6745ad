"""Time-optimal reconfiguration (thesis §5.2–5.3): the CPTD path parametrisation (``cptd``), the particle
swarm optimiser (``pso``), the planning problem they solve together (``plan``, Table 5.1), the contact
check of a transition on the move (``transition_check``) and the robots' footprint geometry
(``footprint``) both use."""
