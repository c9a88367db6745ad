"""A campaign's design checked before it runs (``twin.sweep.checks``, ``twin.sweep.design``): Hypothesis
fuzzing of ``--vary`` strings (unknown keys, malformed distributions, empty values, values off every grid
of the schema) always gives exit 2 with one line naming the key and nothing written, or a campaign whose
every sample is a valid scenario; the issue's own commands; grids; repeated ``--vary``; ``--max-errors``."""

from __future__ import annotations

import contextlib
import io
import tempfile
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from twin.cli import EXIT_FAILED, EXIT_INVALID, EXIT_OK, main
from twin.scenario import Scenario, scenario_dict
from twin.sweep.design import make_design

SCENARIO = "ch3_exp1_infinity"
PROBE = Path(__file__).resolve().parents[1] / "run" / "probe_station.yaml"
VALID_KEYS = (
    "robots.*.hardware.mass_kg",
    "robots.leader.hardware.battery_v",
    "robots.0.hardware.gear_efficiency",
    "mocap.pos_noise_std_m",
    "radio.loss_prob",
    "robots.leader.controller.v_max_m_s",
)
GRID_KEYS = ("mocap.latency_s", "radio.delay_s", "team_link.delay_s", "timing.control_period_s", "watchdog_s")


def _sweep(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["sweep", SCENARIO, *args])
    return code, out.getvalue(), err.getvalue()


numbers = st.one_of(
    st.floats(-1e3, 1e3, allow_nan=False).map(lambda v: f"{v:.6g}"),
    st.sampled_from(["0", "0.001", "0.005", "0.02", "1e-4", "nan", "inf", "-inf", "", " ", "x", "1,,2"]),
)


@st.composite
def distributions(draw: st.DrawFn) -> str:
    kind = draw(st.sampled_from(["uniform", "normal", "loguniform", "choice", "gauss", ""]))
    args = draw(st.lists(numbers, min_size=0, max_size=4))
    if draw(st.booleans()):
        args.append(f"step={draw(numbers)}")
    text = f"{kind}({','.join(args)})"
    return draw(st.sampled_from([text, text[:-1], text.replace("(", "[", 1), text + ")", " " + text + " "]))


keys = st.one_of(
    st.sampled_from(VALID_KEYS + GRID_KEYS),
    st.sampled_from(VALID_KEYS + GRID_KEYS).map(lambda k: k[:-3] + k[-2:]),  # misspelt: a letter dropped
    st.sampled_from(["seed", "robots.f9.hardware.mass_kg", "robots.7.start.x_m", "seed.x", "a..b", "", " ", "*"]),
    st.text(alphabet="abcdefgmorstu_.*0123", max_size=24),
)
specs = st.one_of(
    st.builds(lambda k, d: f"{k}={d}", keys, distributions()),
    st.builds(
        lambda k, lo, n: f"{k}=uniform({lo},{lo + 0.001 * n},step=0.001)",
        st.sampled_from(GRID_KEYS),
        st.sampled_from([0.0, 0.001, 0.0105, 0.05]),
        st.integers(1, 20),
    ),  # fmt: skip
    keys,  # no "=" at all
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(spec=specs)
def test_any_vary_string_is_one_line_naming_the_key_and_nothing_written_or_a_valid_campaign(spec: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "campaign"
        code, _, err = _sweep("--samples", "4", "--vary", spec, "--out", str(out), "--check")
        assert not out.exists()
    assert code in (EXIT_OK, EXIT_INVALID), err
    event(f"exit {code}")
    if code == EXIT_INVALID:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: --vary") and "Traceback" not in err, err
        key = spec.partition("=")[0].strip()
        assert all(part in lines[0] for part in key.split(".") if part != "*"), (spec, lines[0])
        return
    raw = scenario_dict(SCENARIO)
    design = make_design(raw, [spec], 4, 0, "sobol")
    for values, seed in zip(design.values(), design.seeds()):  # every sample a valid scenario, with its values
        dump = Scenario.model_validate(design.scenario(raw, values, seed)).model_dump(mode="json")
        assert all(_get(dump, key) == value for key, value in values.items()), (spec, values)


def _get(node: Any, key: str) -> Any:
    """The value at an expanded key (list elements by index or name) of a scenario's dump."""
    for part in key.split("."):
        if isinstance(node, list):
            node = node[int(part)] if part.isdigit() else next(e for e in node if e.get("name") == part)
        else:
            node = node[part]
    return node


def test_latencies_off_the_tick_grid_are_refused_before_anything_runs_and_the_message_gives_the_grid(
    tmp_path: Path,
) -> None:
    code, out, err = _sweep(
        "--samples", "2", "--vary", "mocap.latency_s=uniform(0.005,0.02)", "--out", str(tmp_path / "s")
    )
    assert code == EXIT_INVALID and out == "" and not (tmp_path / "s").exists()
    assert err.startswith("error: --vary mocap.latency_s=uniform(0.005,0.02): sample 0 draws 0.0177")
    assert "not an integer multiple of the physics step 0.001 s" in err
    assert err.rstrip().endswith("draw on the grid, uniform(0.005,0.02,step=0.001)")
    vary = "mocap.latency_s=uniform(0.005,0.02,step=0.001)"
    assert _sweep("--samples", "64", "--vary", vary, "--check")[0] == EXIT_OK
    drawn = {v["mocap.latency_s"] for v in make_design(scenario_dict(SCENARIO), [vary], 64, 0, "sobol").values()}
    assert drawn == {round(0.005 + 0.001 * k, 3) for k in range(16)}  # every grid point, none between


def test_a_misspelt_key_is_refused_naming_the_key_value_sample_and_rule(tmp_path: Path) -> None:
    vary = "robots.*.hardware.masss_kg=uniform(10.3,12.5)"
    code, _, err = _sweep("--samples", "2", "--vary", vary, "--out", str(tmp_path / "s"))
    assert code == EXIT_INVALID and not (tmp_path / "s").exists()
    assert "robots.leader.hardware.masss_kg=uniform(10.3,12.5): sample 0 draws" in err
    assert "Extra inputs are not permitted" in err and "twin schema" in err


def test_vary_may_be_repeated_and_a_key_given_twice_is_an_error(tmp_path: Path) -> None:
    battery, mass = "robots.leader.hardware.battery_v=uniform(11,12)", "robots.leader.hardware.mass_kg=uniform(10,12)"
    out = tmp_path / "s"
    code, _, _ = _sweep("--samples", "1", "--duration", "0.2", "--vary", battery, "--vary", mass, "--out", str(out))
    assert code == EXIT_OK
    columns = pq.read_table(out / "summary.parquet").column_names
    assert {"value.robots.leader.hardware.battery_v", "value.robots.leader.hardware.mass_kg"} <= set(columns)
    code, _, err = _sweep("--samples", "1", "--vary", battery, "--vary", battery.replace("11,", "10,"), "--check")
    assert code == EXIT_INVALID and "robots.leader.hardware.battery_v is varied twice" in err


def test_max_errors_stops_a_broken_campaign_early(tmp_path: Path) -> None:
    args = ["sweep", str(PROBE), "--samples", "16", "--workers", "1", "--max-errors", "2", "--out", str(tmp_path)]
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main([*args, "--vary", "robots.leader.controller.params.raise_in=choice(step)"])
    rows = pq.read_table(tmp_path / "summary.parquet").to_pylist()
    assert code == EXIT_FAILED and len(rows) == 2 and all(r["error"] for r in rows)
    assert "stopped after 2 errors (--max-errors 2): 14 samples not run" in err.getvalue()
