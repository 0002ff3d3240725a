"""Several runs side by side (``autotamp report DIR1 DIR2 ...``): models, methods, commits.

Every (run, model, method) of the runs is one column. The comparison has
their success rates per scenario in one table, a head-to-head table (how many
cases one column solves and another does not, on the cases both ran), and
the list of the cases where the columns disagree, each mark linking to that
run's page of the pair. Infrastructure errors are not results here either:
a case counts in a head-to-head only where both columns have a result.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from autotamp.eval import run_folder
from autotamp.eval.run_folder import pair_folder, pair_stem
from autotamp.eval.store import ResultStore, settled
from autotamp.eval.tables import Report, markdown_table, method_label, tables
from autotamp.report.casepage import verdict
from autotamp.report.webpage import esc, page, table


@dataclass(frozen=True)
class Column:
    run: str
    model: str
    method: str

    def title(self) -> str:
        label = method_label(self.method)[1]
        model = "" if self.model == "-" else f", {self.model}"
        return f"{self.run}: {label}{model}" if self.run else f"{label}{model}"


def _labels(directories: Sequence[Path]) -> list[str]:
    """Short distinct names for the runs: their folder names, with parents where they clash."""
    names = [d.resolve().name for d in directories]
    if len(set(names)) == len(names):
        return names
    return [str(d) for d in directories]


@dataclass
class Comparison:
    columns: list[Column]
    #: (scenario, case) -> column -> (state, row)
    outcomes: dict[tuple[str, int], dict[Column, tuple[str, dict[str, Any]]]]
    rates: list[list[str]]
    links: dict[Column, Path]

    def head_to_head(self) -> list[list[str]]:
        """Row column solves, header column does not: counts over the cases both have results."""
        header = ["solves / the other does not", *(c.title() for c in self.columns)]
        rows = [header]
        for a in self.columns:
            cells = [a.title()]
            for b in self.columns:
                if a == b:
                    cells.append("-")
                    continue
                n = sum(
                    1
                    for by in self.outcomes.values()
                    if a in by and b in by and by[a][0] == "success" and by[b][0] == "failure"
                )
                cells.append(str(n))
            rows.append(cells)
        return rows

    def differences(self) -> list[tuple[str, int, dict[Column, tuple[str, dict[str, Any]]]]]:
        """The cases where the columns with a result do not all agree."""
        out = []
        for (scenario, case), by in sorted(self.outcomes.items()):
            states = {s for s, _ in by.values() if s != "error"}
            if len(states) > 1:
                out.append((scenario, case, by))
        return out

    def markdown(self) -> str:
        diffs = self.differences()
        return "\n".join(
            [
                "## Success rates\n",
                markdown_table(self.rates),
                "## Head to head (row solves, column does not)\n",
                markdown_table(self.head_to_head()),
                f"{len(diffs)} case{'s' if len(diffs) != 1 else ''} where the runs disagree.",
            ]
        )


def compare(directories: Sequence[str | os.PathLike]) -> Comparison:
    """Reads every run's results; ``ValueError`` names a directory without results."""
    paths = [Path(d) for d in directories]
    for d in paths:
        if not run_folder.has_results(d):
            raise ValueError(f"no {run_folder.RESULTS} in {d}")
    runs = [
        (label, d, settled(ResultStore(run_folder.results_path(d)).rows()))
        for label, d in zip(_labels(paths), paths, strict=True)
    ]
    return compare_rows(runs)


def compare_rows(runs: Sequence[tuple[str, Path, list[dict[str, Any]]]]) -> Comparison:
    """The comparison of ``(label, directory, rows)`` runs, one row per pair each."""
    columns: list[Column] = []
    outcomes: dict[tuple[str, int], dict[Column, tuple[str, dict[str, Any]]]] = {}
    links: dict[Column, Path] = {}
    reports: list[tuple[str, Report]] = []
    scenario_order = [s for group in tables().values() for s in group]
    for label, d, rows in runs:
        report = Report(rows)
        reports.append((label, report))
        for model, method in report.row_keys():
            column = Column(label, model, method)
            columns.append(column)
            links[column] = d
        for row in rows:
            column = Column(label, str(row.get("model") or "-"), str(row["method"]))
            outcomes.setdefault((str(row["scenario"]), int(row["case"])), {})[column] = (
                verdict(row),
                row,
            )
    present = {s for _, r in reports for s in r.scenarios()}
    scenarios = [s for s in scenario_order if s in present] + sorted(present - set(scenario_order))
    rates = [["Run", "Model", "Method", *scenarios]]
    for label, report in reports:
        for row in report.table(tuple(scenarios))[1:]:
            rates.append([label, row[0], row[2], *row[3:]])
    return Comparison(columns, outcomes, rates, links)


def write_comparison(comparison: Comparison, out: str | os.PathLike) -> Path:
    """``out/index.html``: the comparison's tables and its disagreeing cases, linked."""
    target_dir = Path(out)
    target_dir.mkdir(parents=True, exist_ok=True)
    marks = {"success": ("ok", "&#10003;"), "failure": ("fail", "&#10007;"), "error": ("err", "!")}
    diffs = comparison.differences()
    rows = ["<table class='grid'><thead><tr><th>case</th>"]
    rows += [f"<th>{esc(c.title())}</th>" for c in comparison.columns]
    rows.append("</tr></thead><tbody>")
    for scenario, case, by in diffs:
        any_row = next(iter(by.values()))[1]
        rows.append(f"<tr><td class='case'>{esc(any_row.get('case_id') or case)}</td>")
        for column in comparison.columns:
            if column not in by:
                rows.append("<td>-</td>")
                continue
            state = by[column][0]
            css, mark = marks[state]
            folder = pair_folder(column.method, None if column.model == "-" else column.model)
            page_path = comparison.links[column] / run_folder.page_file(
                pair_stem(scenario, folder, case)
            )
            href = os.path.relpath(page_path, target_dir)
            rows.append(f"<td class='{css}'><a href='{esc(href)}'>{mark} {esc(state)}</a></td>")
        rows.append("</tr>")
    rows.append("</tbody></table>")
    runs = "".join(
        f"<li>{esc(label)}: <a href='{esc(os.path.relpath(d / run_folder.INDEX, target_dir))}'>"
        f"{esc(d)}</a></li>"
        for label, d in dict((c.run, comparison.links[c]) for c in comparison.columns).items()
    )
    body = [
        "<h1>Runs compared</h1>",
        f"<ul>{runs}</ul>",
        "<h2>Success rates</h2>",
        table(comparison.rates),
        "<p>Success rate (successes/cases) [95% Wilson interval].</p>",
        "<h2>Head to head</h2>",
        "<p>How many cases the row's column solves and the header's column fails, "
        "counted over the cases both have a result for.</p>",
        table(comparison.head_to_head()),
        f"<h2>Cases where they disagree ({len(diffs)})</h2>",
        "".join(rows) if diffs else "<p>None: every case has the same outcome in every run.</p>",
    ]
    path = target_dir / run_folder.INDEX
    path.write_text(page("autotamp: runs compared", body))
    return path
