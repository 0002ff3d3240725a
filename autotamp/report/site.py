"""The static report site of a run: ``index.html``, a page per pair, a picture per episode.

``OUT/index.html`` is the front page: the paper's tables as HTML tables
(sortable), failure reasons per method, and per scenario a grid with the
methods as columns and the cases as rows, each cell a thumbnail linking to
the pair's page ``OUT/cases/<scenario>/<method>-<model>/<case>.html``.
Pictures are SVG files under ``OUT/pictures/`` (every name of the run folder is
in :mod:`autotamp.eval.run_folder`), drawn once per episode (a
picture newer than its episode file is kept). Everything is plain files that
work opened from disk, offline.
"""

from __future__ import annotations

import json
import os
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from autotamp.eval import run_folder
from autotamp.eval.run_folder import pair_folder, pair_stem
from autotamp.eval.store import settled
from autotamp.eval.tables import Report, method_label, scenario_note, tables
from autotamp.report.casepage import case_page, reasons, verdict
from autotamp.report.compare import compare_rows
from autotamp.report.pictures import episode_svg, series_svg
from autotamp.report.webpage import esc, legend, page, table
from autotamp_envs import dataset
from autotamp_envs.registry import get_scenario

#: Points of an executed path drawn at most (paths are sampled at the simulation's rate).
DRAWN_POINTS = 400

#: Reason categories for the failure table: (name, words that mark it), first match wins.
REASON_KINDS = (
    ("collision", ("collided",)),
    ("time limit", ("time limit", "longer than the")),
    ("too fast", ("too fast",)),
    ("left the workspace", ("outside the workspace",)),
    ("missed the goal", ("did not end at its goal",)),
    ("plan rejected", ("plan rejected", "command rejected")),
    ("task not accomplished", ("not accomplished", "formula is not satisfied")),
    ("case timeout", ("case time limit",)),
)


def reason_kind(text: str) -> str:
    """The category of one failure reason (``collision``, ``time limit``...), else ``other``."""
    low = text.lower()
    for name, marks in REASON_KINDS:
        if any(m in low for m in marks):
            return name
    return "other"


@dataclass
class Pair:
    """One row of the results with where its page and pictures go."""

    row: dict[str, Any]
    folder: str
    state: str
    why: list[str]
    pictures: list[tuple[str, str]] = field(default_factory=list)
    robots: int = 1

    @property
    def key(self) -> tuple[str, str]:
        return (str(self.row.get("model") or "-"), str(self.row["method"]))

    @property
    def stem(self) -> str:
        return pair_stem(self.row["scenario"], self.folder, int(self.row["case"]))

    @property
    def page(self) -> str:
        return run_folder.page_file(self.stem)


def _label(method: str, model: str) -> str:
    label = method_label(method)[1]
    return label if model == "-" else f"{label} ({model})"


class _Cases:
    """Dataset cases and scenario objects, loaded once per scenario (None when unknown)."""

    def __init__(self) -> None:
        self.cases: dict[str, list[Any] | None] = {}

    def case(self, scenario: str, index: int) -> Any:
        if scenario not in self.cases:
            try:
                self.cases[scenario] = dataset.load(scenario)
            except (ValueError, KeyError, OSError):
                self.cases[scenario] = None
        cases = self.cases[scenario]
        return cases[index] if cases is not None and 0 <= index < len(cases) else None


def _thin(path: list[list[float]]) -> list[list[float]]:
    if len(path) <= DRAWN_POINTS:
        return path
    step = len(path) / (DRAWN_POINTS - 1)
    return [path[int(k * step)] for k in range(DRAWN_POINTS - 1)] + [path[-1]]


def _draw(out: Path, pair: Pair, episode: dict[str, Any], case: Any, fresh_after: float) -> None:
    """Writes the pair's pictures unless they are newer than its episode file."""
    steps = episode.get("steps") or [
        {"plans": None, "trajectories": episode.get("trajectories"), "attempt": 1}
    ]
    scenario = get_scenario(pair.row["scenario"])
    for k, step in enumerate(steps, start=1):
        last = k == len(steps)
        rel = run_folder.picture_file(pair.stem, None if last else k)
        caption = pair.state
        if len(steps) > 1:
            said = "; ".join(reasons(step)) if "violations" in step else ""
            caption = f"attempt {k} of {len(steps)}: {pair.state if last else 'failed'}"
            caption += f" ({said})" if said and not step.get("success") else ""
        pair.pictures.append((caption, rel))
        target = out / rel
        if target.exists() and target.stat().st_mtime >= fresh_after:
            continue
        trajectories = {a: _thin(t) for a, t in (step.get("trajectories") or {}).items() if t}
        svg = episode_svg(
            scenario,
            case.task,
            plans=step.get("plans"),
            trajectories=trajectories,
            title=f"{pair.row.get('case_id')}: {caption}",
        )
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(svg)


def build_pairs(out: Path, rows: list[dict[str, Any]], *, pictures: bool = True) -> list[Pair]:
    """Writes every pair's pictures and page; returns the pairs for the front page."""
    cases = _Cases()
    pairs = [
        Pair(
            row=row,
            folder=pair_folder(str(row["method"]), row.get("model")),
            state=verdict(row),
            why=reasons(row),
        )
        for row in settled(rows)
    ]
    pairs.sort(key=lambda p: (p.row["scenario"], p.key, int(p.row["case"])))
    by_column: dict[tuple[str, str, str], list[Pair]] = {}
    for pair in pairs:
        by_column.setdefault((pair.row["scenario"], *pair.key), []).append(pair)
    for column in by_column.values():
        for k, pair in enumerate(column):
            case = cases.case(pair.row["scenario"], int(pair.row["case"]))
            pair.robots = len(case.starts) if case is not None else 1
            episode = None
            path = out / pair.row["episode"] if pair.row.get("episode") else None
            if path is not None and path.exists():
                episode = json.loads(path.read_text())
                if pictures and case is not None:
                    _draw(out, pair, episode, case, path.stat().st_mtime)
            root = "../" * pair.page.count("/")
            before = root + column[k - 1].page if k > 0 else None
            after = root + column[k + 1].page if k + 1 < len(column) else None
            series = _series(episode)
            html_text = case_page(
                pair.row,
                episode,
                case,
                label=_label(*reversed(pair.key)),
                root=root,
                pictures=[(c, root + p) for c, p in pair.pictures],
                series=series,
                nav=(before, after),
                n_robots=pair.robots,
            )
            target = out / pair.page
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(html_text)
    return pairs


def _series(episode: dict[str, Any] | None) -> str | None:
    """The reward and robustness plot of a velocity episode (``series`` in its file)."""
    if not episode or not episode.get("series"):
        return None
    data = episode["series"]
    named = {k: v for k, v in data.items() if k != "t"}
    return series_svg(data["t"], named)


def _command_lines(out: Path) -> list[str]:
    path = out / run_folder.COMMAND
    try:
        recorded = json.loads(path.read_text())
    except (OSError, ValueError):
        return []
    runs = recorded.get("runs", [recorded]) if isinstance(recorded, dict) else []
    return [
        "autotamp "
        + " ".join(str(a) for a in run.get("argv", []))
        + (f"  ({run['started']})" if run.get("started") else "")
        for run in runs
        if isinstance(run, dict)
    ]


def _tables_html(rows: list[dict[str, Any]]) -> list[str]:
    report = Report(rows)
    known = report.scenarios()
    groups = tables()
    others = tuple(sorted(s for s in known if not any(s in v for v in groups.values())))
    if others:
        groups["Other scenarios"] = others
    parts = []
    for title, scenarios in groups.items():
        present = tuple(s for s in scenarios if s in known)
        if not present:
            continue
        notes = ", ".join(f"{s}: {scenario_note(s)}" for s in present)
        parts += [
            f"<h3>{esc(title)}</h3>",
            table(report.table(present)),
            f"<p>Success rate (successes/cases) [95% Wilson interval]. {esc(notes)}.</p>",
        ]
    note = report.errors_note()
    if note:
        parts.append(f"<p class='err'>{esc(note)}</p>")
    parts += ["<h3>Cost and time per method</h3>", table(report.costs())]
    return parts


def _reasons_html(pairs: list[Pair]) -> str:
    counts: dict[tuple[str, str], Counter] = {}
    for pair in pairs:
        if pair.state == "success":
            continue
        kinds = (
            {"could not run (infrastructure)"}
            if pair.state == "error"
            else {reason_kind(w) for w in pair.why}
        )
        counts.setdefault(pair.key, Counter()).update(kinds)
    if not counts:
        return "<p>No failures.</p>"
    kinds = sorted({k for c in counts.values() for k in c})
    rows = [["Model", "Method", *kinds]]
    for (model, method), c in counts.items():
        rows.append([model, _label(method, "-"), *(str(c.get(k, 0)) for k in kinds)])
    return table(rows)


def _grid(scenario: str, pairs: list[Pair], columns: list[tuple[str, str]]) -> str:
    cells: dict[tuple[int, tuple[str, str]], Pair] = {(int(p.row["case"]), p.key): p for p in pairs}
    cases = sorted({int(p.row["case"]) for p in pairs})
    ids = {int(p.row["case"]): p.row.get("case_id") or str(p.row["case"]) for p in pairs}
    out = ["<table class='grid'><thead><tr><th>case</th>"]
    out += [
        f"<th data-method='{esc(method)}'>{esc(_label(method, model))}</th>"
        for model, method in columns
    ]
    out.append("</tr></thead><tbody>")
    marks = {"success": ("ok", "&#10003;"), "failure": ("fail", "&#10007;"), "error": ("err", "!")}
    for index in cases:
        out.append(f"<tr><td class='case'>{esc(ids[index])}</td>")
        for column in columns:
            pair = cells.get((index, column))
            if pair is None:
                out.append(f"<td data-method='{esc(column[1])}'>-</td>")
                continue
            css, mark = marks[pair.state]
            why = "; ".join(pair.why) if pair.state != "success" else "success"
            thumb = (
                f"<img loading='lazy' src='{esc(pair.pictures[-1][1])}' alt=''>"
                if pair.pictures
                else ""
            )
            first = esc(pair.why[0]) if pair.why and pair.state != "success" else "success"
            out.append(
                f"<td class='{css}' data-method='{esc(column[1])}' title='{esc(why)}'>"
                f"<a href='{esc(pair.page)}'>{thumb}<span class='why'>{mark} {first}</span></a>"
                "</td>"
            )
        out.append("</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def write_site(
    out: str | os.PathLike, rows: list[dict[str, Any]], *, pictures: bool = True
) -> Path:
    """Writes the whole site of a run into ``out``; returns the path of ``index.html``."""
    out = Path(out)
    pairs = build_pairs(out, rows, pictures=pictures)
    counts = Counter(p.state for p in pairs)
    columns = Report(r for r in (p.row for p in pairs)).row_keys()
    scenarios = list(dict.fromkeys(p.row["scenario"] for p in pairs))
    robots = max((p.robots for p in pairs), default=1)
    commands = _command_lines(out)
    body = [
        f"<h1>Evaluation: {esc(out.resolve().name)}</h1>",
        f"<p>{len(pairs)} pairs: <span class='ok'>{counts['success']} succeeded</span>, "
        f"<span class='fail'>{counts['failure']} failed</span>"
        + (f", <span class='err'>{counts['error']} could not run</span>" if counts["error"] else "")
        + f". Written {esc(time.strftime('%Y-%m-%d %H:%M:%S'))}.</p>",
    ]
    if commands:
        body.append("<pre>" + esc("\n".join(commands)) + "</pre>")
    body += ["<h2 id='tables'>Tables</h2>", *_tables_html([p.row for p in pairs])]
    if len(columns) > 1:
        versus = compare_rows([("", out, [p.row for p in pairs])])
        body += [
            "<h2 id='versus'>Method against method</h2>",
            "<p>How many cases the row's method solves and the column's fails, over the "
            "cases both have a result for.</p>",
            table(versus.head_to_head()),
        ]
    body += ["<h2 id='reasons'>Why pairs failed</h2>", _reasons_html(pairs)]
    body.append("<p>Pairs by the kinds of their failure reasons (a pair can have several).</p>")
    method_options = "".join(
        f"<option value='{esc(m)}'>{esc(_label(m, '-'))}</option>"
        for m in dict.fromkeys(method for _, method in columns)
    )
    scenario_options = "".join(f"<option>{esc(s)}</option>" for s in scenarios)
    body += [
        "<h2 id='cases'>Every case</h2>",
        "<p>Each cell links to the pair's page: the instruction, both formulas, every LLM "
        "round and the reasons in words. Hover a cell for all its reasons.</p>",
        legend(robots),
        "<div class='filters'><label><input type='checkbox' id='failures'> failures only"
        "</label>"
        f"<label>method <select id='method'><option value=''>all</option>{method_options}"
        "</select></label>"
        f"<label>scenario <select id='scenario'><option value=''>all</option>"
        f"{scenario_options}</select></label> <small>(in the address too: "
        "index.html?failures=1&amp;method=autotamp&amp;scenario=Wall)</small></div>",
    ]
    for scenario in scenarios:
        mine = [p for p in pairs if p.row["scenario"] == scenario]
        present = [c for c in columns if any(p.key == c for p in mine)]
        body += [
            f"<section class='scenario' data-scenario='{esc(scenario)}' id='{esc(scenario)}'>",
            f"<h2>{esc(scenario)}</h2>",
            _grid(scenario, mine, present),
            "</section>",
        ]
    path = out / run_folder.INDEX
    path.write_text(page(f"autotamp evaluation: {out.resolve().name}", body))
    return path
