"""Fault-tolerant cooperative control (thesis §4): each robot's fault detection and diagnosis (``fdd``, the
two-stage Kalman filter of §4.1), the decision between re-assignment and re-coordination (``decision``),
the re-assignment by graph theory and by the Hungarian algorithm (``assignment``, §4.2) and the FTCC
supervisor of Algorithm 4.1 (``ftcc``)."""
