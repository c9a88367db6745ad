"""The fault space of the shipped FTCC teams: every robot × wheel × {severe, non-severe} γ × two fault times.

Each case is its team's scenario with its ``faults`` replaced by one loss of effectiveness; it is run on
the scenario's own plant and sensors, seed 0 unless told, and scored:

- ``contacts``: collision episodes between two robots (``collision`` events; walls and obstacles apart,
  in ``other_contacts``);
- ``false_alarms``: the run's ``false_alarms`` (detections on motors with no fault) and ``contact_alarms``;
- ``decision_ok``: exactly one decision, on the faulty robot, ``reassign`` for γ ≥ γ̄ = 0.65 and
  ``recoordinate`` below (``controllers.fault.decision``), with γ̂ within 0.05 of γ;
- ``formation_ok``: every follower still in the formation within the team's bounds after the decision
  (``formation_distance_error_after_m`` and, for the lab teams, ``formation_angle_error_after_deg``: the
  bounds of ``tests/twin/run/test_ch4_scenarios.py``);
- ``stopped``: the executive found no safe transition and stopped the team (``reconfiguration_failed``);
  such a case is safe but not back in formation, and counts as an exception to explain;
- ``final_speed_m_s``: the fastest robot's largest true speed over the run's last second (a stopped team
  is at rest).

``python -m twin.bench.fault_space --out runs/fault_space --table docs/fault_space.md`` runs the whole matrix
(160 cases, 26 min on two cores here) and writes the table; ``--teams`` narrows it to some teams.
ch4_sim3_recoordination is ch4_sim2_hungarian's team with another fault: the matrix replaces the fault,
so its cases are ch4_sim2_hungarian's and are run once, under that name.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from controllers.fault.decision import GAMMA_BAR
from controllers.qgv import WHEELS
from twin.outputs.runlog import read_events, table_columns
from twin.run.runner import run_scenario
from twin.scenario import Scenario, scenario_dict, scenario_path


@dataclass(frozen=True)
class Team:
    """A shipped FTCC team and how its cases are judged."""

    scenario: str
    fault_times_s: tuple[float, float]
    """The thesis's fault time and a second one at another point of the mission [s]."""
    distance_bound_m: float
    angle_bound_deg: float | None = None
    duration_s: float | None = None
    """The cases' duration [s] (None: the scenario's) ..."""
    after_decision_s: float | None = None
    """... and the start of the errors after the decision (``metrics.after_decision_s``): a transition
    that waits for the faulty robot to leave takes longer than the thesis's, on the lab's 0.75 m triangle.
    ch5_sim_pso's cases stop at 130 s: after a fault at 35 s and a pause of about 30 s its leader reaches the
    end of its 44 m line at about 133 s and halts at once (an open polyline's speed steps to zero); the
    followers, linearised about a point ahead of their axle (Remark 3.2), overshoot the halted slots and
    turn about, 9 cm short. That is the end of the mission, not the fault tolerance the matrix scores."""


TEAMS = (
    Team("ch4_sim1_graph", (80.0, 60.0), 0.05),
    Team("ch4_sim2_hungarian", (45.0, 35.0), 0.05),
    Team("ch4_exp1_severe", (12.0, 18.0), 0.08, 10.0, duration_s=55.0, after_decision_s=25.0),
    Team("ch4_exp2_degraded", (13.0, 22.0), 0.08, 10.0, duration_s=55.0, after_decision_s=25.0),
    Team("ch5_sim_pso", (45.0, 35.0), 0.05, duration_s=130.0),
)
SAME_TEAM = {"ch4_sim3_recoordination": "ch4_sim2_hungarian"}
"""Teams whose cases are another's (module docstring)."""
GAMMAS = (0.85, 0.4)
"""A severe and a non-severe loss of effectiveness (γ̄ = 0.65 between them)."""
GAMMA_TOL = 0.05


@dataclass(frozen=True)
class Case:
    team: str
    robot: str
    wheel: str
    gamma: float
    t_s: float
    seed: int = 0

    @property
    def id(self) -> str:
        return f"fs_{self.team}_{self.robot}_{self.wheel}_g{round(self.gamma * 100)}_t{round(self.t_s)}_s{self.seed}"


@dataclass
class Result:
    case: Case
    status: str
    contacts: int
    other_contacts: int
    false_alarms: int
    contact_alarms: int
    contact_gated_periods: int
    decision: str
    decision_ok: bool
    formation_ok: bool
    stopped: bool
    transition_min_clearance_m: float | None
    worst_formation_error_m: float | None
    reason: str = ""
    final_speed_m_s: float | None = None

    @property
    def ok(self) -> bool:
        safe = self.status == "ok" and self.contacts == 0 and self.false_alarms == 0
        return safe and self.decision_ok and (self.formation_ok or self.stopped)


def cases(teams: Iterable[str] | None = None, seed: int = 0) -> list[Case]:
    """Every case of the named teams (all of :data:`TEAMS` by default)."""
    wanted = set(teams) if teams is not None else None
    out = []
    for team in TEAMS:
        if wanted is not None and team.scenario not in wanted:
            continue
        robots = [r["name"] for r in scenario_dict(team.scenario)["robots"]]
        for robot in robots:
            for wheel in WHEELS:
                for gamma in GAMMAS:
                    for t in team.fault_times_s:
                        out.append(Case(team.scenario, robot, wheel, gamma, t, seed))
    return out


def scenario_for(case: Case) -> Scenario:
    """The team's scenario with the case's fault instead of its own (and the team's duration)."""
    team = next(t for t in TEAMS if t.scenario == case.team)
    raw = scenario_dict(case.team)
    if team.duration_s is not None:
        raw["duration_s"] = team.duration_s
    if team.after_decision_s is not None:
        raw["metrics"] = {**raw.get("metrics", {}), "after_decision_s": team.after_decision_s}
    raw |= {
        "id": case.id,
        "seed": case.seed,
        "faults": [
            {
                "robot": case.robot,
                "wheel": case.wheel,
                "t_s": case.t_s,
                "kind": "loss_of_effectiveness",
                "gamma": case.gamma,
            }
        ],
    }
    return Scenario.model_validate(raw)


def run_case(case: Case, out_root: Path, keep: bool = False) -> Result:
    """Run one case into ``out_root/<case id>`` and score it (the run directory is removed unless ``keep``)."""
    scn = scenario_for(case)
    outcome = run_scenario(scn, scenario_path(case.team), out_root, plots=False)
    run_dir = Path(out_root) / scn.id
    result = score(case, outcome.metrics, read_events(run_dir), scn)
    truth = table_columns(run_dir, "truth")
    last = truth["t"] >= scn.duration_s - 1.0
    result.final_speed_m_s = float(np.abs(truth["v"][last]).max())
    if not keep:
        shutil.rmtree(run_dir, ignore_errors=True)
    return result


def score(case: Case, metrics: dict[str, Any], events: list[dict[str, Any]], scn: Scenario) -> Result:
    """The case's row (module docstring)."""
    team = next(t for t in TEAMS if t.scenario == case.team)
    robots = set(scn.robot_names)
    pairs = [e for e in events if e["type"] == "collision"]
    contacts = sum(e["a"] in robots and e["b"] in robots for e in pairs)
    decisions = [e for e in events if e["type"] == "decision" and e["decision"] != "none"]
    expected = "reassign" if case.gamma >= GAMMA_BAR else "recoordinate"
    decision_ok = (
        len(decisions) == 1
        and decisions[0]["robot"] == case.robot
        and decisions[0]["wheel"] == case.wheel
        and decisions[0]["decision"] == expected
        and abs(float(decisions[0]["gamma_hat"]) - case.gamma) <= GAMMA_TOL
    )
    # the team stopped (no safe transition); a re-assignment that only missed its tolerance is not formation_ok
    failed = [e for e in events if e["type"] == "reconfiguration_failed" and e.get("team") == "stopped"]
    # the followers of the formation in force after the decision (``twin.outputs.metrics.ftcc_metrics``)
    errors = [v for k, v in metrics.items() if k.startswith("formation_distance_error_after_m.")]
    angles = [v for k, v in metrics.items() if k.startswith("formation_angle_error_after_deg.")]
    known = [e for e in errors if e is not None and math.isfinite(e)]
    formation_ok = bool(errors) and len(known) == len(errors) and max(known) <= team.distance_bound_m
    if team.angle_bound_deg is not None:
        formation_ok = formation_ok and all(a is not None and a <= team.angle_bound_deg for a in angles)
    return Result(
        case=case,
        status=str(metrics.get("status")),
        contacts=contacts,
        other_contacts=len(pairs) - contacts,
        false_alarms=int(metrics.get("false_alarms", 0)),
        contact_alarms=int(metrics.get("contact_alarms", 0)),
        contact_gated_periods=int(metrics.get("contact_gated_periods", 0)),
        decision=",".join(f"{e['robot']}:{e['decision']}" for e in decisions) or "none",
        decision_ok=decision_ok,
        formation_ok=formation_ok,
        stopped=bool(failed),
        transition_min_clearance_m=metrics.get("transition_min_clearance_m"),
        worst_formation_error_m=max(known) if known else None,
        reason=failed[0]["reason"] if failed else "",
    )


PAGE_INTRO = """# The fault space of the FTCC teams

Every robot × wheel × {{γ = 0.85 (severe), γ = 0.4 (non-severe)}} × two fault times of each shipped FTCC team,
on the team's own plant and sensors, seed {seed}: {n} cases. Made by

    python -m twin.bench.fault_space --out runs/fault_space --table docs/fault_space.md --json runs/fault_space.json

(160 cases, 26 min on two cores here; `twin/bench/fault_space.py` says how each case is built and scored).
`ch4_sim3_recoordination` is `ch4_sim2_hungarian`'s team with another fault: its cases are those of
`ch4_sim2_hungarian`. The lab teams run 55 s with the errors "after" from 25 s after the decision
(a transition that lets the faulty robot out first takes longer than the thesis's), `ch5_sim_pso` 130 s
(before its leader halts at the end of its line: `Team.duration_s`) with the errors from 75 s after
the decision (its faulty robot parks first, on its weak motor). Columns: the decision(s) taken;
robot–robot contact episodes; detections on motors without a fault; alarms dismissed as raised near
contact; control periods the contact watch gated; the closest footprints from the decision to
`reconfiguration_done` (true poses); the worst formation error after the decision; in formation within
the team's bounds (5 cm; lab 8 cm and 10°). "stopped safely": no contact-free transition was found and
the team came to rest, the reason in a `reconfiguration_failed` event (quoted below the table).

"""


def page(results: list[Result], seed: int = 0) -> str:
    """``docs/fault_space.md``: the introduction, the table and the reasons of every stop."""
    stops = [f"- `{r.case.id}`: {r.reason}" for r in results if r.stopped]
    body = PAGE_INTRO.format(seed=seed, n=len(results)) + table(results)
    return body + ("\nStopped safely:\n\n" + "\n".join(stops) + "\n" if stops else "")


def table(results: list[Result]) -> str:
    """A markdown table of the results, one row per case, then the totals."""
    head = (
        "| team | robot | wheel | γ | t [s] | decision | contacts | false alarms | alarms in contact | "
        "gated periods | min clearance [m] | worst error after [m] | in formation | verdict |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    rows = []
    for r in results:
        c = r.case
        clearance = "" if r.transition_min_clearance_m is None else f"{r.transition_min_clearance_m:.3f}"
        error = "" if r.worst_formation_error_m is None else f"{r.worst_formation_error_m:.3f}"
        verdict = "ok" if r.ok else "FAIL"
        if r.ok and r.stopped:
            verdict = "stopped safely"
        rows.append(
            f"| {c.team} | {c.robot} | {c.wheel} | {c.gamma:g} | {c.t_s:g} | {r.decision} | {r.contacts} | "
            f"{r.false_alarms} | {r.contact_alarms} | {r.contact_gated_periods} | {clearance} | {error} | "
            f"{'yes' if r.formation_ok else 'no'} | {verdict} |"
        )
    n = len(results)
    totals = (
        f"\n{n} cases: {sum(r.contacts for r in results)} robot–robot contacts, "
        f"{sum(r.false_alarms for r in results)} false alarms, "
        f"{sum(not r.decision_ok for r in results)} wrong decisions, "
        f"{sum(r.stopped for r in results)} stopped safely, {sum(not r.ok for r in results)} failed.\n"
    )
    return head + "\n".join(rows) + "\n" + totals


def _result(row: dict[str, Any]) -> Result:
    """A :class:`Result` back from its ``--json`` row."""
    fields = {k: v for k, v in row.items() if k in Result.__dataclass_fields__ and k != "case"}
    return Result(case=Case(**row["case"]), **fields)


def _run(args: tuple[Case, Path]) -> Result:
    return run_case(*args)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m twin.bench.fault_space", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/fault_space"), help="where the runs go")
    parser.add_argument("--teams", nargs="*", help="only these teams (scenario ids)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2, help="runs at once (processes)")
    parser.add_argument("--table", type=Path, help="write the markdown table here")
    parser.add_argument("--json", type=Path, help="write the results here")
    parser.add_argument("--from-json", type=Path, help="run nothing: rewrite the table from these results")
    args = parser.parse_args(argv)
    if args.from_json:
        results = [_result(r) for r in json.loads(args.from_json.read_text())]
        if args.table:
            args.table.write_text(page(results, args.seed))
        return 1 if any(not r.ok for r in results) else 0
    teams = [SAME_TEAM.get(t, t) for t in args.teams] if args.teams else None
    todo = cases(teams, args.seed)
    args.out.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(max_workers=max(args.jobs, 1)) as pool:
        results = []
        for r in pool.map(_run, [(c, args.out) for c in todo]):
            results.append(r)
            print(
                f"{r.case.id}: {'ok' if r.ok else 'FAIL'} {r.decision} contacts={r.contacts} "
                f"false_alarms={r.false_alarms} stopped={r.stopped} {r.reason}",
                flush=True,
            )
    if args.table:
        args.table.write_text(page(results, args.seed))
    if args.json:
        args.json.write_text(json.dumps([asdict(r) | {"ok": r.ok} for r in results], indent=1, default=str))
    failed = [r for r in results if not r.ok]
    print(table(results).splitlines()[-1])
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
