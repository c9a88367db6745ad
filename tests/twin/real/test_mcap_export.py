"""``twin export --mcap``: the file opens with the ``mcap`` reader, its message counts and log times match
the run's logs, its poses decode (protobuf, through the MCAP project's decoder) to the logged samples,
and ``twin import`` reads it back."""

from __future__ import annotations

import json
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from twin.cli import EXIT_INVALID, EXIT_OK, main
from twin.outputs.runlog import read_events, table_columns
from twin.run.runner import run_scenario
from twin.scenario import load_scenario


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A two-robot lab formation with a moving obstacle, a fault and the FDD, 8 s."""
    root = tmp_path_factory.mktemp("export")
    raw = yaml.safe_load(Path("scenarios/ch4_exp1_severe.yaml").read_text())
    raw.update(id="export_me", duration_s=8)
    raw["faults"] = [{"robot": "f1", "wheel": "left", "kind": "loss_of_effectiveness", "gamma": 0.5, "t_s": 4.0}]
    raw["obstacles"] = [{"name": "cart", "center_m": [2.0, 2.0], "size_m": [0.4, 0.4], "velocity_m_s": [-0.05, 0.0]}]
    raw.pop("ftcc", None)
    path = root / "s.yaml"
    path.write_text(yaml.safe_dump(raw))
    scn, p = load_scenario(str(path))
    return run_scenario(scn, p, root / "runs", plots=False).run_dir


def test_the_export_opens_and_matches_the_logs(run: Path, tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    assert main(["export", str(run), "--mcap", str(out)]) == EXIT_OK
    times: dict[str, list[int]] = defaultdict(list)
    decoded: dict[str, list] = defaultdict(list)
    with open(out, "rb") as f:
        protobuf = DecoderFactory()
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            times[channel.topic].append(message.log_time)
            if channel.topic in ("/optitrack/f1", "/events"):
                decode = protobuf.decoder_for(channel.message_encoding, schema)
                assert decode is not None
                decoded[channel.topic].append(decode(message.data))
            if channel.topic == "/duty/f1":
                assert schema is not None and schema.name == "qgv.duty"
                assert set(json.loads(message.data)) == {"left", "right"}
    counts = Counter({k: len(v) for k, v in times.items()})
    truth, events = table_columns(run, "truth"), read_events(run)
    robots = list(dict.fromkeys(truth["robot"]))
    assert counts["/tf"] == len(np.unique(truth["t"]))
    assert counts["/events"] == len(events) > 0
    assert counts["/scene"] == 1 + len(np.arange(0.1, truth["t"].max() + 1e-9, 0.1))  # the moving obstacle
    for r in robots:
        mocap, control = table_columns(run, "mocap", r), table_columns(run, "control", r)
        assert counts[f"/optitrack/{r}"] == int(mocap["valid"].sum())
        assert times[f"/optitrack/{r}"] == [round(t * 1e9) for t in mocap["t"][mocap["valid"]]]
        assert times[f"/duty/{r}"] == [round(t * 1e9) for t in control["t"]]
        assert counts[f"/motors/{r}"] == len(table_columns(run, "motors", r)["t"])
        assert counts[f"/fdd/{r}"] > 0
    everything = sorted(t for v in times.values() for t in v)
    assert everything[0] == 0 and everything[-1] == max(round(t * 1e9) for t in truth["t"])
    f1 = table_columns(run, "mocap", "f1")
    ok = f1["valid"]
    first = decoded["/optitrack/f1"][0]
    assert first.pose.position.x == pytest.approx(f1["x"][ok][0])
    assert first.timestamp.seconds + 1e-9 * first.timestamp.nanos == pytest.approx(f1["t_capture"][ok][0])
    fault = next(m for m in decoded["/events"] if m.message.startswith("fault_injected"))
    assert json.loads(fault.message.split(" ", 1)[1])["gamma"] == 0.5
    back = tmp_path / "back"
    assert main(["import", str(out), "--out", str(back)]) == EXIT_OK  # Foxglove PoseInFrame, protobuf
    again = table_columns(back, "mocap", "f1")
    np.testing.assert_allclose(again["x"], f1["x"][ok], atol=1e-12)
    np.testing.assert_allclose(again["t"], f1["t_capture"][ok] - f1["t_capture"][ok][0], atol=1e-9)
    assert main(["export", str(run), "--mcap", str(out)]) == EXIT_INVALID  # never overwritten
