"""Summaries of a results file laid out like the paper's Tables I and II.

Success rates come with their counts and a 95% Wilson score interval (it
stays inside [0, 1] and behaves at 0% and 100%, where the normal
approximation does not). Rows are (model, method) pairs in the paper's order.
Pairs that could not run (infrastructure errors, :mod:`autotamp.eval.errors`)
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

from agents import METHODS
from autotamp.eval import run_folder
from autotamp.eval.errors import is_error
from autotamp.eval.store import settled
from autotamp_envs import scenario_class, scenario_names

TABLE_TITLES = ("Table I: single-agent scenarios", "Table II: multi-agent scenarios")


def tables() -> dict[str, tuple[str, ...]]:
    """Table title -> its scenarios: one robot in Table I, several in Table II (registry order)."""
    fixed = scenario_names("fixed")  # procedural levels have curves of their own
    single = tuple(n for n in fixed if scenario_class(n).n_agents == 1)
    multi = tuple(n for n in fixed if scenario_class(n).n_agents > 1)
    return dict(zip(TABLE_TITLES, (single, multi), strict=True))


def scenario_note(name: str) -> str:
    """What the tables print for a scenario (its constraint type, as the paper's columns)."""
    try:
        return scenario_class(name).constraint or name
    except ValueError:
        return name


def _method_order() -> dict[str, int]:
    return {m: i for i, m in enumerate(METHODS)}


def method_label(method: str) -> tuple[str, str]:
    """``(family, label)`` of a method for the tables, from its class."""
    cls = METHODS.get(method)
    if cls is None:
        return ("Other", method)
    return (cls.family, cls.label or method)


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
        order = _method_order()
        return sorted(keys, key=lambda k: (k[0], order.get(k[1], len(order)), k[1]))

    def scenarios(self) -> set[str]:
        return {s for _, _, s in self.cells}

    def table(self, scenarios: tuple[str, ...]) -> list[list[str]]:
        header = ["Model", "Family", "Method", *scenarios]
        body = []
        for model, method in self.row_keys():
            if not any((model, method, s) in self.cells for s in scenarios):
                continue
            family, label = method_label(method)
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
                    method_label(method)[1],
                    str(n),
                    shown,
                    f"{cost / n:.4f}",
                    f"{sum(c.time_s for c in cells) / n:.2f}",
                ]
            )
        return [header, *body]

    def errors_note(self) -> str:
        """One sentence on the pairs that could not run ('' when every pair ran)."""
        errors = sum(c.errors for c in self.cells.values())
        if not errors:
            return ""
        return (
            f"{errors} pair{'s' if errors > 1 else ''} could not run (infrastructure errors, "
            "counted as missing in the cells): not in the rates; rerun the same command to "
            "retry them."
        )

    def markdown(self) -> str:
        parts = []
        known = self.scenarios()
        groups = tables()
        from autotamp.eval.levels import procgen_levels

        levels = {n for lv in procgen_levels(known).values() for _, n in lv}
        others = tuple(
            sorted(s for s in known if s not in levels and not any(s in v for v in groups.values()))
        )
        if others:
            groups["Other scenarios"] = others
        for title, scenarios in groups.items():
            present = tuple(s for s in scenarios if s in known)
            if not present:
                continue
            parts.append(f"## {title}\n")
            parts.append(markdown_table(self.table(present)))
            notes = ", ".join(f"{s}: {scenario_note(s)}" for s in present)
            parts.append(f"\nSuccess rate (successes/cases) [95% Wilson interval]. {notes}.\n")
        note = self.errors_note()
        if note:
            parts.append(note + "\n")
        parts.append("## Cost and time per method\n")
        parts.append(markdown_table(self.costs()))
        return "\n".join(parts)

    def write(self, directory: str | Path) -> dict[str, Path]:
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        paths = {"markdown": out / run_folder.TABLE_MARKDOWN, "csv": out / run_folder.TABLE_CSV}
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


def markdown_table(rows: list[list[str]]) -> str:
    """A Markdown table; ``rows[0]`` is the header."""
    header, *body = rows
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in body]
    return "\n".join(lines) + "\n"
