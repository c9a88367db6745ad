"""``twin show``: a scenario with every default written out, which runs as the scenario it came from."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pytest
import yaml

from twin.cli import EXIT_INVALID, EXIT_OK, main
from twin.outputs.metrics import is_timing_key
from twin.run.runner import run_scenario
from twin.scenario import SCENARIO_DIR, list_scenarios, load_scenario
from twin.scenario.resolved import resolved_scenario

SHIPPED = [sid for sid, _ in list_scenarios()]
SHORT_S = 0.3
"""Simulated seconds of each run compared: the set-up, the first control periods and every log's first rows."""


def _show(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["show", *args])
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize("sid", SHIPPED)
def test_the_shown_scenario_is_the_same_run_as_its_id(sid: str, tmp_path: Path) -> None:
    """Saved anywhere and run, ``twin show``'s output gives the id's metrics, timing keys aside, and loads to
    the same resolved scenario (so the text misses no key and adds none)."""
    code, text, err = _show(sid)
    assert code == EXIT_OK, err
    shown = tmp_path / "elsewhere" / f"{sid}.yaml"
    shown.parent.mkdir()
    shown.write_text(text)
    from_id, path = load_scenario(sid, {"duration_s": SHORT_S})
    from_text, _ = load_scenario(str(shown), {"duration_s": SHORT_S})
    assert resolved_scenario(from_text, shown) == resolved_scenario(from_id, path)
    a = run_scenario(from_id, path, tmp_path / "id", plots=False).metrics
    b = run_scenario(from_text, shown, tmp_path / "shown", plots=False).metrics
    assert a["status"] == b["status"] == "ok"
    assert {k: v for k, v in a.items() if not is_timing_key(k)} == {k: v for k, v in b.items() if not is_timing_key(k)}


def test_every_key_is_written_and_overrides_apply() -> None:
    """Defaults the file leaves out are in the text (the timing, the resolved OptiTrack profile, each robot's
    hardware); the command line's --sensors and --seed are applied as ``twin run`` applies them."""
    code, text, _ = _show("ch3_sim1_infinity", "--sensors", "lab", "--seed", "7")
    assert code == EXIT_OK
    shown = yaml.safe_load(text)
    written = yaml.safe_load((SCENARIO_DIR / "ch3_sim1_infinity.yaml").read_text())
    assert "timing" not in written and shown["timing"] == {"physics_dt_s": 0.001, "control_period_s": 0.05}
    assert shown["sensors"] == "lab" and shown["seed"] == 7
    assert shown["mocap"]["latency_s"] == 0.01 and shown["mocap"]["pos_noise_std_m"] == 0.001  # the lab profile
    assert shown["robots"][0]["hardware"]["motor_resistance_ohm"] == [2.06, 2.06]  # thesis Table 4.1
    assert list(shown["robots"][0]["controller"])[0] == "type"


def test_a_replays_source_is_made_absolute() -> None:
    code, text, _ = _show("openloop_replay")
    assert code == EXIT_OK
    source = Path(yaml.safe_load(text)["robots"][0]["controller"]["source"])
    assert source.is_absolute() and source == (SCENARIO_DIR / "data" / "replay_s_turn.csv").resolve()


def test_an_unknown_scenario_is_exit_2_naming_it() -> None:
    code, text, err = _show("no_such_scenario")
    assert code == EXIT_INVALID and text == ""
    assert err.startswith("error: no_such_scenario: no such scenario id or file") and "ch3_sim1_infinity" in err
