"""Summaries of a results file laid out like the paper's Tables I and II.

Success rates come with their counts and a 95% Wilson score interval (it
stays inside [0, 1] and behaves at 0% and 100%, where the normal
approximation does not). Rows are (model, method) pairs in the paper's order.
Pairs that could not run (infrastructure errors, :mod:`agents.eval.errors`)
are not results: they are left out of the rates and counted beside them.
"""

from __future__ import annotations

import csv
import io
import math
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.eval.errors import is_error
from agents.eval.store import settled

TABLES = {
    "Table I: single-agent scenarios": ("HouseWorld1", "HouseWorld2", "ChipsChallenge"),
    "Table II: multi-agent scenarios": ("Overcooked", "Rover", "Wall"),
}
SCENARIO_NOTES = {
    "HouseWorld1": "Soft Time Constraint",
    "HouseWorld2": "Hard Time Constraint",
    "ChipsChallenge": "Hard Geometric Constraints",
    "Overcooked": "Hard Time & Geometric",
    "Rover": "Hard Time & Geometric",
    "Wall": "Hard Time & Geometric",
}
# (method id, family, label) in the paper's row order; unknown methods follow.
METHODS = (
    ("end2end", "LLMs as Motion Planners", "End-to-end Motion Planning"),
    ("task_naive", "LLMs as Task Planners", "Task Planning (naive)"),
    ("saycan", "LLMs as Task Planners", "SayCan"),
    ("task_feedback", "LLMs as Task Planners", "Task Planning (feedback)"),
    ("translate", "LLMs as Translators", "No Corrections"),
    ("translate_syntax", "LLMs as Translators", "Syntax"),
    ("autotamp", "LLMs as Translators", "Syntax + Semantics (AutoTAMP)"),
    ("nl2tl", "LLMs as Translators", "NL2TL + Syntax + Semantics"),
    ("oracle", "Planner upper bound", "Oracle (reference STL)"),
)
_ORDER = {m: i for i, (m, _, _) in enumerate(METHODS)}
_LABEL = {m: (family, label) for m, family, label in METHODS}


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclass
class Cell:
    successes: int = 0
    n: int = 0
    cost_usd: float = 0.0
    unpriced: int = 0
    time_s: float = 0.0
    errors: int = 0

    @property
    def rate(self) -> float:
        return self.successes / self.n if self.n else float("nan")

    def text(self) -> str:
        missing = f", {self.errors} missing (errors)" if self.errors else ""
        if not self.n:
            return f"-{missing}"
        lo, hi = wilson_interval(self.successes, self.n)
        rate = f"{100 * self.rate:.1f}% ({self.successes}/{self.n})"
        return f"{rate} [{100 * lo:.1f}-{100 * hi:.1f}]{missing}"


class Report:
    def __init__(self, rows: Iterable[dict[str, Any]]):
        self.cells: dict[tuple[str, str, str], Cell] = defaultdict(Cell)
        for row in settled(rows):
            key = (str(row.get("model") or "-"), str(row["method"]), str(row["scenario"]))
            cell = self.cells[key]
            if is_error(row):
                cell.errors += 1
                continue
            cell.n += 1
            cell.successes += bool(row.get("success"))
            cost = row.get("cost_usd")
            if cost is None:
                cell.unpriced += 1
            else:
                cell.cost_usd += float(cost)
            cell.time_s += float(row.get("total_time_s") or 0.0)

    def row_keys(self) -> list[tuple[str, str]]:
        keys = {(model, method) for model, method, _ in self.cells}
        return sorted(keys, key=lambda k: (k[0], _ORDER.get(k[1], len(_ORDER)), k[1]))

    def scenarios(self) -> set[str]:
        return {s for _, _, s in self.cells}

    def table(self, scenarios: tuple[str, ...]) -> list[list[str]]:
        header = ["Model", "Family", "Method", *scenarios]
        body = []
        for model, method in self.row_keys():
            if not any((model, method, s) in self.cells for s in scenarios):
                continue
            family, label = _LABEL.get(method, ("Other", method))
            cells = [
                self.cells[(model, method, s)].text() if (model, method, s) in self.cells else "-"
                for s in scenarios
            ]
            body.append([model, family, label, *cells])
        return [header, *body]

    def costs(self) -> list[list[str]]:
        header = ["Model", "Method", "Pairs", "Cost (USD)", "Cost per pair", "Mean time (s)"]
        body = []
        for model, method in self.row_keys():
            cells = [c for (mo, me, _), c in self.cells.items() if (mo, me) == (model, method)]
            n = sum(c.n for c in cells)
            if not n:
                continue
            cost = sum(c.cost_usd for c in cells)
            unpriced = sum(c.unpriced for c in cells)
            shown = f"{cost:.4f}" + (f" (+{unpriced} unpriced)" if unpriced else "")
            body.append(
                [
                    model,
                    _LABEL.get(method, ("", method))[1],
                    str(n),
                    shown,
                    f"{cost / n:.4f}",
                    f"{sum(c.time_s for c in cells) / n:.2f}",
                ]
            )
        return [header, *body]

    def markdown(self) -> str:
        parts = []
        for title, scenarios in TABLES.items():
            present = tuple(s for s in scenarios if s in self.scenarios())
            if not present:
                continue
            parts.append(f"## {title}\n")
            parts.append(_markdown_table(self.table(present)))
            notes = ", ".join(f"{s}: {SCENARIO_NOTES[s]}" for s in present)
            parts.append(f"\nSuccess rate (successes/cases) [95% Wilson interval]. {notes}.\n")
        errors = sum(c.errors for c in self.cells.values())
        if errors:
            parts.append(
                f"{errors} pair{'s' if errors > 1 else ''} could not run (infrastructure "
                "errors, 'missing' above): not counted in the rates; rerun the same command "
                "to retry them.\n"
            )
        parts.append("## Cost and time per method\n")
        parts.append(_markdown_table(self.costs()))
        return "\n".join(parts)

    def write(self, directory: str | Path) -> dict[str, Path]:
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        paths = {"markdown": out / "table.md", "csv": out / "table.csv"}
        paths["markdown"].write_text(self.markdown())
        buffer = io.StringIO()
        writer = csv.writer(buffer)
        writer.writerow(
            [
                "model",
                "method",
                "scenario",
                "successes",
                "cases",
                "rate",
                "ci_low",
                "ci_high",
                "cost_usd",
                "mean_time_s",
                "errors",
            ]
        )
        for (model, method, scenario), cell in sorted(self.cells.items()):
            lo, hi = wilson_interval(cell.successes, cell.n)
            writer.writerow(
                [
                    model,
                    method,
                    scenario,
                    cell.successes,
                    cell.n,
                    f"{cell.rate:.4f}",
                    f"{lo:.4f}",
                    f"{hi:.4f}",
                    f"{cell.cost_usd:.6f}",
                    f"{cell.time_s / cell.n:.3f}" if cell.n else "nan",
                    cell.errors,
                ]
            )
        paths["csv"].write_text(buffer.getvalue())
        return paths


def _markdown_table(rows: list[list[str]]) -> str:
    header, *body = rows
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in body]
    return "\n".join(lines) + "\n"
