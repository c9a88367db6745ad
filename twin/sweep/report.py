"""``DIR/report.html``: what a campaign shows, in one self-contained page (figures inline).

- the campaign: scenario, samples, seed, sampler, each varied key with its distribution, wall time per
  sample;
- the samples that errored (no result: neither a pass nor a fail), each with the first line of its error;
- the pass rate against the scenario's ``acceptance`` criteria (the runs with ``acceptance_passed``) over
  the samples that ran, with its 95 % Wilson interval (``scipy.stats.binomtest``), and each criterion's
  own rate;
- the distribution of each key metric (the acceptance metrics, else tracking and distance metrics):
  quantiles and a histogram;
- each key metric against each varied value (a scatter per pair) and their Spearman rank correlation,
  largest first: which parameter breaks the controller.
"""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

DEFAULT_METRICS = ("tracking_rmse_m", "max_tracking_error_m", "min_robot_distance_m", "collisions")


def wilson(k: int, n: int) -> tuple[float, float]:
    """95 % Wilson score interval of a pass rate k/n."""
    if n == 0:
        return (math.nan, math.nan)
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    return float(ci.low), float(ci.high)


def _numbers(rows: list[dict[str, Any]], key: str) -> np.ndarray:
    return np.array([float(r[key]) if isinstance(r.get(key), int | float) else math.nan for r in rows])


def _figure(draw: Any) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3.6, 2.6), dpi=90)
    draw(ax)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return f'<img src="data:image/png;base64,{base64.b64encode(buf.getvalue()).decode()}">'


def _median(v: np.ndarray) -> float:
    return float(np.nanmedian(v)) if np.isfinite(v).any() else math.nan


def key_metrics(rows: list[dict[str, Any]], criteria: list[str]) -> list[str]:
    present = {k for r in rows for k, v in r.items() if isinstance(v, int | float) and not isinstance(v, bool)}
    chosen = [k for k in criteria if k in present] or [k for k in DEFAULT_METRICS if k in present]
    return chosen[:8]


def write_report(
    rows: list[dict[str, Any]], campaign: dict[str, Any], criteria: list[str], path: Path
) -> dict[str, Any]:
    """Write the page; return its headline figures (pass rate and interval, samples, failures)."""
    ran = [r for r in rows if not r.get("error")]
    errored = [r for r in rows if r.get("error")]
    n = len(ran)
    passed = sum(bool(r.get("acceptance_passed")) for r in ran)
    low, high = wilson(passed, n)
    figures: dict[str, Any] = {
        "samples": len(rows),
        "ran": n,
        "errors": len(errored),
        "first_errors": [(r.get("sample"), str(r["error"])) for r in errored[:5]],
        "passed": passed,
        "pass_rate": passed / n if n else math.nan,
    }
    figures |= {"pass_rate_ci95": [low, high]}
    varied = [k for k in sorted({k for r in rows for k in r}) if k.startswith("value.")]
    wall = _numbers(ran, "wall_s")
    parts = [
        "<!doctype html><meta charset='utf-8'><title>twin sweep</title>",
        "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}td,th{border:1px solid #ccc;"
        "padding:2px 6px;text-align:right}img{margin:2px}</style>",
        f"<h1>Campaign: {html.escape(str(campaign.get('scenario')))}</h1>",
        f"<p>{len(rows)} samples: {n} ran, {len(errored)} errored (no result); seed {campaign.get('seed')}, "
        f"sampler {campaign.get('sampler')}; wall time per sample: median {_median(wall):.2f} s.</p>",
        "<h2>Varied</h2><ul>"
        + "".join(f"<li><code>{html.escape(v)}</code></li>" for v in campaign.get("vary", []))
        + "</ul>",
    ]
    if errored:
        parts.append(
            f"<h2>Errors</h2><p>{len(errored)} samples have no result: neither passed nor failed, and left out "
            "of every figure below.</p><table><tr><th>sample</th><th>error</th></tr>"
            + "".join(
                f"<tr><td>{r.get('sample')}</td><td style='text-align:left'>{html.escape(str(r['error']))}</td></tr>"
                for r in errored
            )
            + "</table>"
        )
    if criteria:
        parts.append(
            f"<h2>Acceptance</h2><p><b>{passed} / {n} passed = {figures['pass_rate']:.1%}</b> of the samples that ran "
            f"(95 % Wilson interval {low:.1%} – {high:.1%})</p><table><tr><th>criterion</th><th>passed</th></tr>"
        )
        for c in criteria:
            held = sum(bool(r.get(f"acceptance.{c}")) for r in ran)
            parts.append(f"<tr><td>{html.escape(c)}</td><td>{held} / {n}</td></tr>")
        parts.append("</table>")
    metrics = key_metrics(ran, criteria)
    parts.append(
        "<h2>Key metrics</h2><table><tr><th>metric</th>"
        + "".join(f"<th>{q}</th>" for q in ("min", "5 %", "median", "95 %", "max"))
        + "</tr>"
    )
    for m in metrics:
        v = _numbers(ran, m)
        v = v[np.isfinite(v)]
        q = np.quantile(v, [0, 0.05, 0.5, 0.95, 1]) if len(v) else [math.nan] * 5
        parts.append(f"<tr><td>{html.escape(m)}</td>" + "".join(f"<td>{x:.4g}</td>" for x in q) + "</tr>")
    parts.append("</table><p>")
    for m in metrics:
        v = _numbers(ran, m)
        parts.append(_figure(lambda ax, v=v, m=m: (ax.hist(v[np.isfinite(v)], bins=20), ax.set_xlabel(m))))
    parts.append("</p><h2>Metrics against the varied values</h2>")
    correlations = []
    for m in metrics:
        y = _numbers(ran, m)
        for key in varied:
            x = _numbers(ran, key)
            ok = np.isfinite(x) & np.isfinite(y)
            if ok.sum() >= 3 and np.ptp(x[ok]) > 0 and np.ptp(y[ok]) > 0:
                rho = float(stats.spearmanr(x[ok], y[ok]).statistic)
                correlations.append((abs(rho), rho, m, key, x, y))
    correlations.sort(key=lambda c: -c[0])
    figures["spearman"] = {f"{m} ~ {k}": rho for _, rho, m, k, _, _ in correlations}
    parts.append("<table><tr><th>metric</th><th>varied value</th><th>Spearman ρ</th></tr>")
    parts += [
        f"<tr><td>{html.escape(m)}</td><td>{html.escape(k)}</td><td>{rho:+.2f}</td></tr>"
        for _, rho, m, k, _, _ in correlations
    ]
    parts.append("</table><p>")
    for _strength, _rho, m, k, x, y in correlations[:24]:
        parts.append(
            _figure(
                lambda ax, x=x, y=y, m=m, k=k: (
                    ax.scatter(x, y, s=8),
                    ax.set_xlabel(k.removeprefix("value.")),
                    ax.set_ylabel(m),
                )
            )
        )
    parts.append("</p>")
    path.write_text("\n".join(parts))
    return figures
