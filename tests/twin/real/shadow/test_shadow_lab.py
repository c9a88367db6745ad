"""``twin shadow`` between the example ground station and ``twin serve`` of a worn robot, all on 127.0.0.1 in
real time: the calibrated shadow over 30 s (no alarm, its horizon error, every datagram forwarded, tracking
as without it), a motor fault the shadow is not told of, and the same robot shadowed without calibration.

Wall time (two cores): ~80 s for the 30 s runs with and without the shadow, ~30 s for the fault run."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
from websockets.sync.client import connect

from twin.outputs.runlog import read_events, table_columns

from .conftest import CALIBRATION, HOST, LiveClient, ground_station, serve, shadow, worn_lab

MEDIAN_BOUND_M = 0.004
"""The calibrated shadow's median horizon error at 1 s is below this: measured 1.1–1.6 mm on this robot
(docs/shadow.md), against 2–3 mm for its bound and 5–10 mm for the same robot uncalibrated."""


def _metrics(run_dir: Path) -> dict:
    return json.loads((run_dir / "metrics.json").read_text())


def _sent(station_stderr: str) -> int:
    return int(re.search(r"(\d+) commands sent", station_stderr).group(1))  # type: ignore[union-attr]


def test_calibrated_shadow_runs_30_s_without_alarm_forwarding_every_datagram(tmp_path: Path, started) -> None:
    lab = worn_lab(tmp_path)
    served = serve(lab, tmp_path / "served", 30)
    started.append(served)
    natnet, robot = served.ready["natnet"]["command_port"], served.ready["robots"]["leader"]["port"]
    shadowed = shadow(tmp_path / "shadow", natnet, robot, "--calibration", str(CALIBRATION))
    started.append(shadowed)
    proxy_port = shadowed.ready["proxies"]["leader"]["port"]
    station = ground_station(lab, natnet, proxy_port, 30)
    assert station.returncode == 0, station.stderr
    assert served.finish()[0] == 0
    code, out, err = shadowed.finish(interrupt=True)
    assert code == 0, err
    run = tmp_path / "shadow" / "ch3_exp1_infinity"
    m, sm = _metrics(run), _metrics(tmp_path / "served" / "worn_lab")
    assert "gap_alarm" not in {e["type"] for e in read_events(run)}
    assert m["shadow_predictions.leader"] >= 100 and m["shadow_horizon_error_m_median.leader"] < MEDIAN_BOUND_M
    # every datagram forwarded: the station's commands (and its hello) reached the robot, every reply came back;
    # the station's last command meets a finished run, which answers it with its end (one empty datagram)
    sent = _sent(station.stderr) + 1
    accepted = sm["command_datagrams_accepted.leader"]
    assert m["proxy_forwarded_to_robot.leader"] == sent and accepted == sent - 1
    assert m["proxy_forwarded_to_station.leader"] == len(table_columns(run, "telemetry")["t"]) + 1 == accepted + 1
    assert m["proxy_malformed"] == 0 and m["proxy_kernel_dropped_to_robot.leader"] == 0
    mine, theirs = table_columns(run, "commands"), table_columns(tmp_path / "served" / "worn_lab", "commands")
    # the served run logs every command it accepted but the hello; the shadow also the one that came too late
    assert len(mine["t"]) == sent and len(theirs["t"]) == accepted - 1
    for k in ("duty_left", "duty_right"):
        assert np.array_equal(mine[k][1:accepted], theirs[k])
    # the same robot driven without the shadow in between
    direct = serve(lab, tmp_path / "direct", 30)
    started.append(direct)
    alone = ground_station(lab, direct.ready["natnet"]["command_port"], direct.ready["robots"]["leader"]["port"], 30)
    assert alone.returncode == 0 and direct.finish()[0] == 0
    without = _metrics(tmp_path / "direct" / "worn_lab")["tracking_rmse_m"]
    assert abs(sm["tracking_rmse_m"] - without) <= 0.10 * without, (sm["tracking_rmse_m"], without)


def test_a_motor_fault_is_named_within_2_s_and_an_uncalibrated_robot_at_once(tmp_path: Path, started) -> None:
    """Two shadows in a chain (station → uncalibrated shadow → calibrated shadow → robot): the right motor
    loses half its effectiveness at 6 s, which neither is told; the calibrated one's first alarm comes after
    it, within 2 s, naming the right wheel; the uncalibrated one reports the robot differs from the model
    within its first 10 s. The calibrated run directory is then read by twin compare, plot, export, render."""
    fault_s = 6.0
    lab = worn_lab(tmp_path, fault_at_s=fault_s)
    served = serve(lab, tmp_path / "served", 10)
    started.append(served)
    natnet = served.ready["natnet"]["command_port"]
    robot = served.ready["robots"]["leader"]["port"]
    calibrated = shadow(tmp_path / "cal", natnet, robot, "--calibration", str(CALIBRATION), "--foxglove", "0")
    started.append(calibrated)
    nominal = shadow(tmp_path / "nominal", natnet, calibrated.ready["proxies"]["leader"]["port"])
    started.append(nominal)
    viewer = f"ws://{HOST}:{calibrated.ready['foxglove']['port']}"
    with connect(viewer, subprotocols=["foxglove.sdk.v1"], open_timeout=20) as ws:
        live = LiveClient(ws, ("/ghost/leader", "/shadow/leader", "/optitrack/leader"))
        station = ground_station(lab, natnet, nominal.ready["proxies"]["leader"]["port"], 10)
        assert station.returncode == 0, station.stderr
        assert served.finish()[0] == 0
        results = {name: p.finish(interrupt=True) for name, p in (("cal", calibrated), ("nominal", nominal))}
        shown = live.join()
    assert all(code == 0 for code, _, _ in results.values()), results
    injected = [e for e in read_events(tmp_path / "served" / "worn_lab") if e["type"] == "fault_injected"]
    assert [e["t"] for e in injected] == [fault_s]
    cal = tmp_path / "cal" / "ch3_exp1_infinity"
    alarms = [e for e in read_events(cal) if e["type"] == "gap_alarm"]
    assert alarms and alarms[0]["robot"] == "leader" and alarms[0]["wheel"] == "right"
    assert fault_s < alarms[0]["t"] <= fault_s + 2.0, alarms[0]
    nom = tmp_path / "nominal" / "ch3_exp1_infinity"
    mismatch = [e for e in read_events(nom) if e["type"] == "model_mismatch"]
    first = float(table_columns(nom, "shadow")["t"][0])
    assert mismatch and mismatch[0]["t"] <= first + 10.0 and "twin identify" in mismatch[0]["advice"]
    assert "model_mismatch" not in {e["type"] for e in read_events(cal)}
    assert "twin identify" in results["nominal"][2]
    # the live view showed the real robot, its ghost and the error: every prediction, as it finished
    rows = table_columns(cal, "shadow")
    ghost_ns = [ns for topic, ns, _ in shown if topic == "/ghost/leader"]
    assert live.schemas["/ghost/leader"] == "foxglove.PoseInFrame" and ghost_ns == [round(t * 1e9) for t in rows["t"]]
    errors = [json.loads(p) for topic, _, p in shown if topic == "/shadow/leader"]
    assert [e["error_m"] for e in errors] == list(rows["error_m"])
    assert [e["alarm"] for e in errors] == list(rows["t"] >= alarms[0]["t"])  # raised at the first alarm, kept
    assert sum(topic == "/optitrack/leader" for topic, _, _ in shown) > 500
    _read_by_every_command(tmp_path, cal, tmp_path / "served" / "worn_lab")


def _read_by_every_command(tmp_path: Path, run: Path, served: Path) -> None:
    """twin compare (the shadow's motion capture against the served run's truth), plot, export, render."""
    from twin.cli import main

    assert main(["compare", str(served), str(run), "--out", str(tmp_path / "compare"), "--align", "none"]) == 0
    compared = json.loads((tmp_path / "compare" / "compare.json").read_text())["candidates"][0]
    assert compared["ape_rmse_m"] < 0.005  # the motion capture's 1 mm noise, the latency's 10 ms
    assert main(["plot", str(run)]) == 0 and (run / "plots" / "shadow.png").is_file()
    assert main(["export", str(run), "--mcap", str(tmp_path / "run.mcap")]) == 0
    from mcap.reader import make_reader

    with (tmp_path / "run.mcap").open("rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert {"/ghost/leader", "/shadow/leader", "/optitrack/leader"} <= topics
    assert main(["render", str(run), "--size", "640x480", "--fps", "5", "--out", str(tmp_path / "v.mp4")]) == 0
    assert (tmp_path / "v.mp4").stat().st_size > 0
