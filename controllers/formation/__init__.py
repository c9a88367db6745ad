"""Formations (thesis §3.3–3.4, §5.1): the leader–follower law in the leader's frame
(``leader_follower``), chapter 5's nonlinear formation controller (``nonlinear``, eqs. 5.1–5.27) and the
impedance obstacle avoidance added to either (``avoidance``, §3.4, eqs. 3.41–3.43)."""
