"""What runs on the lab PC: the contract between the ground station and whatever drives it (``contract``:
pose samples, range scans, the leader's broadcast, the control step and its log fields, the executive's
orders), the per-robot stations (``robot``), the team executive (``team``, its settings and output in
``team_settings``), the contact watch that gates the diagnosis (``contact_watch``), the checked transition
on the move (``moving_reconfiguration``) and chapter 5's planned reconfiguration
(``planned_reconfiguration``). ``docs/ground_station.md`` describes the contract.

Imports numpy and ``controllers``; never ``twin`` or ``mujoco``.
"""
