"""Trajectory tracking (thesis §3.1–3.2): reference paths (``trajectory``), the pose estimator of Remark 3.1
(``estimator``), feedforward (eqs. 3.18–3.20) and feedback linearisation (eqs. 3.5–3.14), the linear MPC on
OSQP (``lmpc``, eqs. 3.21–3.27) and its nonlinear peer (``nmpc``), the command path every tracker shares
(``command``) and the tracker that puts them together (``tracker``)."""
