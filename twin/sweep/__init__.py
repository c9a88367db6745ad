"""``twin sweep``: robustness campaigns over hundreds of runs, from one laptop to a Ray cluster.

``design`` (what varies and the samples drawn), ``campaign`` (running them: resumable, local process pool
or Ray, ``summary.parquet``) and ``report`` (``report.html``: pass rate against the scenario's acceptance
criteria with its interval, distributions, each metric against each varied value). How to run one:
``docs/sweep.md``.
"""
