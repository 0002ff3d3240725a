"""A static HTML page of a run: the tables, and per scenario and method one successful
and one failed episode drawn over the map."""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

import numpy as np


def _episode_picture(out: Path, row: dict[str, Any]) -> str | None:
    """Draws the row's executed trajectories over its case's map; the PNG's path or None."""
    import autotamp_envs
    from autotamp_envs.render import draw_frame, save_png

    if not row.get("episode"):
        return None
    episode = json.loads((out / row["episode"]).read_text())
    env = autotamp_envs.parallel_env(row["scenario"])
    env.reset(options={"case": int(row["case"])})
    trajectories = [np.asarray(t) for t in episode["trajectories"].values()]
    status = "success" if row.get("success") else "failure"
    frame = draw_frame(
        env.scenario,
        env.task,
        trajectories=trajectories,
        status=status,
        attempt=int(row.get("attempts") or 1),
    )
    name = Path(row["episode"]).with_suffix(".png").name
    target = out / "pictures" / row["scenario"] / f"{row['method']}-{name}"
    target.parent.mkdir(parents=True, exist_ok=True)
    save_png(frame, target)
    return str(target.relative_to(out))


def write_html(out: Path, rows: list[dict[str, Any]]) -> Path:
    from agents.eval.report import Report

    report = Report(rows)
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>autotamp evaluation</title>",
        "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
        "td,th{border:1px solid #bbb;padding:4px 8px}img{width:360px;margin:4px}</style>",
        "</head><body><h1>autotamp evaluation</h1>",
        f"<pre>{html.escape(report.markdown())}</pre>",
    ]
    by_scenario: dict[str, dict[str, dict[bool, dict[str, Any]]]] = {}
    for row in rows:
        if row.get("episode"):
            slot = by_scenario.setdefault(row["scenario"], {}).setdefault(row["method"], {})
            slot.setdefault(bool(row.get("success")), row)
    for scenario, methods in sorted(by_scenario.items()):
        parts.append(f"<h2>{html.escape(scenario)}</h2>")
        for method, examples in sorted(methods.items()):
            parts.append(f"<h3>{html.escape(method)}</h3><div>")
            for success in (True, False):
                row = examples.get(success)
                if row is None:
                    continue
                try:
                    picture = _episode_picture(out, row)
                except (OSError, ValueError, RuntimeError, ImportError) as error:
                    parts.append(
                        f"<p>no picture for {html.escape(row['case_id'] or '')}: "
                        f"{html.escape(str(error))}</p>"
                    )
                    continue
                caption = f"{'success' if success else 'failure'}: {row.get('case_id')}"
                parts.append(
                    f"<figure style='display:inline-block'><img src='{picture}'>"
                    f"<figcaption>{html.escape(caption)}</figcaption></figure>"
                )
            parts.append("</div>")
    parts.append("</body></html>")
    path = out / "index.html"
    path.write_text("\n".join(parts))
    return path
