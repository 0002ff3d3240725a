"""Difficulty curves: per procedural family, each method's success against the level.

The tables of :mod:`autotamp.eval.tables` are the paper's (fixed scenarios);
the procedural levels (``Maze-L1`` ... ``Maze-L5``) get one table per family
here, a column per level, each cell the success rate with its 95% Wilson
interval, and a line plot per family for the report site (:func:`curve_svg`).
"""

from __future__ import annotations

import html
from collections.abc import Iterable
from typing import Any

from autotamp.eval.levels import procgen_levels
from autotamp.eval.tables import Cell, Report, markdown_table, method_label, wilson_interval


def curves(report: Report) -> dict[str, dict[tuple[str, str], list[tuple[int, Cell]]]]:
    """Family -> (model, method) -> ``(level, cell)`` per level the run has."""
    out: dict[str, dict[tuple[str, str], list[tuple[int, Cell]]]] = {}
    for family, levels in procgen_levels(report.scenarios()).items():
        rows: dict[tuple[str, str], list[tuple[int, Cell]]] = {}
        for model, method in report.row_keys():
            points = [
                (level, report.cells[(model, method, name)])
                for level, name in levels
                if (model, method, name) in report.cells
            ]
            if points:
                rows[(model, method)] = points
        out[family] = rows
    return out


def curves_markdown(report: Report) -> str:
    """One table per family: success per level, 95% Wilson interval ("" without levels)."""
    parts = []
    for family, rows in curves(report).items():
        levels = sorted({lv for pts in rows.values() for lv, _ in pts})
        header = ["Model", "Method", *[f"L{lv}" for lv in levels]]
        body = []
        for (model, method), points in rows.items():
            by_level = dict(points)
            _, label = method_label(method)
            body.append(
                [model, label, *[by_level[lv].text() if lv in by_level else "-" for lv in levels]]
            )
        parts.append(f"## Difficulty curve: {family}\n")
        parts.append(markdown_table([header, *body]))
        parts.append("\nSuccess rate (successes/cases) [95% Wilson interval] per level.\n")
    return "\n".join(parts)


def curve_svg(family: str, rows: dict[tuple[str, str], list[tuple[int, Cell]]],
              *, width: int = 480, height: int = 220) -> str:  # fmt: skip
    """Success (0-100%) against level, one line per method with its Wilson band."""
    left, right, top, bottom = 44, 150, 24, 30
    levels = sorted({lv for pts in rows.values() for lv, _ in pts}) or [1]
    lo_l, hi_l = levels[0], max(levels[-1], levels[0] + 1)

    def x(level: float) -> float:
        return left + (level - lo_l) / (hi_l - lo_l) * (width - left - right)

    def y(rate: float) -> float:
        return top + (1 - rate) * (height - top - bottom)

    parts: list[str] = [
        f"<svg xmlns='http://www.w3.org/2000/svg' viewBox='0 0 {width} {height}' "
        "font-family='sans-serif' font-size='11' class='curve'>",
        f"<text x='{left}' y='14' font-weight='bold'>{html.escape(family)}: success by level"
        "</text>",
        f"<rect x='{left}' y='{top}' width='{width - left - right}' "
        f"height='{height - top - bottom}' fill='#fafafa' stroke='#999'/>",
    ]
    for rate in (0.0, 0.5, 1.0):
        parts.append(
            f"<text x='{left - 4}' y='{y(rate):.1f}' text-anchor='end' "
            f"dominant-baseline='middle'>{rate:.0%}</text>"
        )
    for lv in levels:
        parts.append(f"<text x='{x(lv):.1f}' y='{height - 12}' text-anchor='middle'>L{lv}</text>")
    palette = ("#1f5fbf", "#c0392b", "#2e8b57", "#8e44ad", "#d35400", "#16a085", "#7f8c8d")
    for k, ((model, method), points) in enumerate(rows.items()):
        color = palette[k % len(palette)]
        band_hi, band_lo, line = [], [], []
        for lv, cell in points:
            lo, hi = wilson_interval(cell.successes, cell.n)
            band_hi.append(f"{x(lv):.1f},{y(hi):.1f}")
            band_lo.append(f"{x(lv):.1f},{y(lo):.1f}")
            line.append(f"{x(lv):.1f},{y(cell.rate):.1f}")
        parts.append(
            f"<polygon points='{' '.join(band_hi + band_lo[::-1])}' fill='{color}' "
            "fill-opacity='0.12' stroke='none'/>"
        )
        _, label = method_label(method)
        name = label if model == "-" else f"{label} ({model})"
        parts.append(
            f"<polyline points='{' '.join(line)}' fill='none' stroke='{color}' "
            f"stroke-width='2'><title>{html.escape(name)}</title></polyline>"
        )
        for point, (lv, cell) in zip(line, points, strict=True):
            cx, cy = point.split(",")
            parts.append(
                f"<circle cx='{cx}' cy='{cy}' r='3' fill='{color}'><title>{html.escape(name)} "
                f"L{lv}: {html.escape(cell.text())}</title></circle>"
            )
        parts.append(
            f"<text x='{width - right + 8}' y='{top + 12 + 14 * k}' fill='{color}'>"
            f"{html.escape(name[:24])}</text>"
        )
    parts.append("</svg>")
    return "\n".join(parts)


def curves_html(rows: Iterable[dict[str, Any]]) -> list[str]:
    """The report site's section: a plot per family (nothing without procedural levels)."""
    report = Report(rows)
    return [curve_svg(family, r) for family, r in curves(report).items() if r]
