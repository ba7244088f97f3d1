"""What a fleet's closed loop reports: per robot and per round, the share of episodes that
succeeded and the model version that proposed them (pure functions over the outcomes)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["Outcome", "summarise", "format_summary"]


@dataclass(frozen=True)
class Outcome:
    """One executed episode: who, when, how it went, what stored it and which model proposed it."""

    robot: str
    round: int
    success: bool
    severity: str
    experience_id: int
    model_id: int | None  # None: the model found no sample and the robot explored
    model_version: int | None


def _rate(items: Sequence[Outcome]) -> float:
    return sum(o.success for o in items) / len(items) if items else 0.0


def summarise(outcomes: Sequence[Outcome], robots: Sequence[str]) -> dict[str, Any]:
    """Success per robot (episodes, successes, rate, severe failures) and per round (rate over the
    fleet, the model versions that proposed), in the robots' and the rounds' order."""
    per_robot = {
        robot: {
            "episodes": len(mine := [o for o in outcomes if o.robot == robot]),
            "successes": sum(o.success for o in mine),
            "severe": sum(o.severity == "severe" for o in mine),
            "rate": round(_rate(mine), 4),
        }
        for robot in robots
    }
    rounds = sorted({o.round for o in outcomes})
    per_round = [
        {
            "round": r,
            "episodes": len(these := [o for o in outcomes if o.round == r]),
            "rate": round(_rate(these), 4),
            "model_versions": sorted({o.model_version for o in these if o.model_version is not None}),
            "explored": sum(o.model_id is None for o in these),
        }
        for r in rounds
    ]
    return {"robots": per_robot, "rounds": per_round, "episodes": len(outcomes), "rate": round(_rate(outcomes), 4)}


def format_summary(summary: dict[str, Any]) -> str:
    """The summary as two small text tables (per robot, then per round)."""
    lines = ["robot        episodes  successes  severe  rate"]
    for robot, s in summary["robots"].items():
        lines.append(f"{robot:<12} {s['episodes']:>8}  {s['successes']:>9}  {s['severe']:>6}  {s['rate']:.2f}")
    lines += ["", "round  episodes  rate  model versions  explored"]
    for r in summary["rounds"]:
        versions = ",".join(str(v) for v in r["model_versions"]) or "-"
        lines.append(f"{r['round']:>5}  {r['episodes']:>8}  {r['rate']:.2f}  {versions:>14}  {r['explored']:>8}")
    lines.append(f"\nall: {summary['episodes']} episodes, success rate {summary['rate']:.2f}")
    return "\n".join(lines)
