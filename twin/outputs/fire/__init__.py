"""What the fire mission adds to a run's outputs (thesis §3.5, §3.6.5): its metrics (``metrics``), its
figures (``plots``) and what its video draws (``video``: the burning area, the perimeter, the UAVs)."""
