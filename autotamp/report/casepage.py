"""The page of one (method, case) pair: why it succeeded or failed, and everything it did.

In order: the verdict in words (each violation, each unmet part of the task,
or the infrastructure error), the figures of the pair, the instruction, the
reference STL beside the method's final STL with their differences marked,
the picture of every attempt, and the agent's whole trace (each LLM round's
prompt and answer, checker messages, semantic rounds, planner calls).
"""

from __future__ import annotations

import json
import math
from typing import Any

from autotamp.eval.errors import is_error
from autotamp.report.webpage import esc, legend, page, table, token_diff
from planners.stl import parse

#: Characters of a prompt shown before the reader opens it whole.
PROMPT_EXCERPT = 600


def verdict(row: dict[str, Any]) -> str:
    """``success``, ``failure`` (a result) or ``error`` (the pair could not run)."""
    if is_error(row):
        return "error"
    return "success" if row.get("success") else "failure"


def planner_note(trace: list[dict[str, Any]]) -> str | None:
    """The last planner call's outcome when it found no verified plan, in words."""
    calls = [e for e in trace if e.get("kind") == "planner"]
    if not calls or calls[-1].get("status") == "solved":
        return None
    last = calls[-1]
    message = f": {last['message']}" if last.get("message") else ""
    return f"the planner's last call ended '{last.get('status')}'{message}"


def reasons(row: dict[str, Any]) -> list[str]:
    """Why a pair failed, in words: each violation per robot, each unmet task part, errors."""
    lines = []
    violations = row.get("violations") or {}
    several = len(violations) > 1
    for agent, items in violations.items():
        lines += [f"{agent}: {v}" if several else str(v) for v in items]
    lines += [str(t) for t in row.get("task_failures") or []]
    if row.get("error"):
        lines.append(str(row.get("reason") or row["error"]))
    if not lines and not row.get("success"):
        rho = row.get("robustness")
        lines.append(
            "the task's formula is not satisfied"
            + (f" (robustness {rho:.3g})" if isinstance(rho, float) and math.isfinite(rho) else "")
        )
    return lines


def _same_formula(a: str, b: str) -> bool:
    try:
        return parse(a) == parse(b)
    except ValueError:
        return False


def _figures(row: dict[str, Any]) -> str:
    def num(key: str, fmt: str = "{:.3g}") -> str:
        value = row.get(key)
        return "-" if value is None else fmt.format(value)

    cost = row.get("cost_usd")
    rows = [
        ["figure", "value"],
        ["robustness", num("robustness")],
        ["attempts", num("attempts", "{}")],
        ["LLM calls", num("llm_calls", "{}")],
        ["tokens in / out", f"{num('input_tokens', '{}')} / {num('output_tokens', '{}')}"],
        ["cost (USD)", "unpriced" if cost is None and row.get("llm_calls") else num("cost_usd")],
        ["planner calls", num("planner_calls", "{}")],
        ["planner time (s)", num("planner_time_s", "{:.2f}")],
        ["LLM time (s)", num("llm_time_s", "{:.2f}")],
        ["total time (s)", num("total_time_s", "{:.2f}")],
    ]
    return table(rows, sortable=False)


def _excerpt(text: str) -> str:
    if len(text) <= PROMPT_EXCERPT:
        return text
    return "... " + text[-PROMPT_EXCERPT:]


def trace_html(trace: list[dict[str, Any]]) -> str:
    """Every event of an agent's trace, in order, LLM rounds numbered."""
    out = []
    rounds = 0
    for event in trace:
        kind = event.get("kind", "?")
        if kind == "act":
            continue
        if kind == "llm":
            rounds += 1
            prompt = str(event.get("prompt", ""))
            meta = (
                f"{event.get('model')}, {event.get('input_tokens')} tokens in, "
                f"{event.get('output_tokens')} out, {float(event.get('latency_s') or 0):.2f} s"
                + (", from the cache" if event.get("cached") else "")
            )
            out.append(
                f"<div class='event llm'><h4>LLM round {rounds}: {esc(event.get('stage', ''))}"
                f"</h4><p>{esc(meta)}</p><p>Prompt (end):</p><pre>{esc(_excerpt(prompt))}</pre>"
                f"<details><summary>whole prompt ({len(prompt)} characters)</summary>"
                f"<pre>{esc(prompt)}</pre></details><p>Answer:</p>"
                f"<pre>{esc(event.get('response', ''))}</pre></div>"
            )
        elif kind == "check":
            problems = event.get("problems") or []
            items = "".join(f"<li>{esc(p)}</li>" for p in problems)
            round_ = f" (round {event['round']})" if "round" in event else ""
            out.append(
                f"<div class='event check'><h4>Checker{esc(round_)}: {len(problems)} "
                f"problem{'s' if len(problems) != 1 else ''}</h4><ul>{items}</ul></div>"
            )
        elif kind == "stl":
            out.append(
                f"<div class='event stl'><h4>Formula ({esc(event.get('source', ''))})</h4>"
                f"<div class='stl'>{esc(event.get('formula', ''))}</div></div>"
            )
        elif kind == "planner":
            rho = event.get("robustness")
            out.append(
                f"<div class='event planner'><h4>Planner: {esc(event.get('status'))}</h4>"
                f"<p>robustness {float(rho):.3g}, {float(event.get('solve_time') or 0):.2f} s"
                f"{': ' + esc(event['message']) if event.get('message') else ''}</p></div>"
            )
        elif kind == "semantic":
            out.append(
                f"<div class='event semantic'><h4>Semantic check, round {esc(event.get('round'))}"
                f"</h4><p>shown: {esc(event.get('shown'))}; outcome: "
                f"{esc(event.get('outcome'))}</p></div>"
            )
        else:
            rest = {k: v for k, v in event.items() if k != "kind"}
            text = json.dumps(rest, default=str)
            out.append(
                f"<div class='event'><h4>{esc(kind)}</h4><pre>{esc(text[:4000])}</pre></div>"
            )
    return "\n".join(out) if out else "<p>No trace recorded.</p>"


def case_page(
    row: dict[str, Any],
    episode: dict[str, Any] | None,
    case: Any,
    *,
    label: str,
    root: str,
    pictures: list[tuple[str, str]],
    series: str | None = None,
    nav: tuple[str | None, str | None] = (None, None),
    n_robots: int = 1,
) -> str:
    """The HTML of one pair's page.

    ``root`` is the relative path to the run directory, ``pictures`` the
    (caption, path) of each attempt's picture, last attempt last; ``series``
    an SVG plot of a velocity episode's reward and robustness over time.
    """
    state = verdict(row)
    case_id = row.get("case_id") or f"{row['scenario']} #{row['case']}"
    words = {"success": "succeeded", "failure": "failed", "error": "could not run"}[state]
    body = [
        f"<p><a href='{root}index.html#{esc(row['scenario'])}'>&larr; the run</a>"
        + "".join(
            f" &middot; <a href='{esc(link)}'>{name}</a>"
            for name, link in zip(("previous case", "next case"), nav, strict=True)
            if link
        )
        + "</p>",
        f"<h1>{esc(case_id)}: {esc(label)}</h1>",
        f"<h2 class='{ {'success': 'ok', 'failure': 'fail', 'error': 'err'}[state] }'>"
        f"The pair {words}</h2>",
    ]
    why = reasons(row)
    note = planner_note(list((episode or {}).get("trace") or []))
    if note and state == "failure":
        why.append(note)
    if state == "error":
        body.append(
            f"<p>An infrastructure error of kind <b>{esc(row.get('error_kind'))}</b>: the pair "
            "is not a result; it is left out of the rates and a rerun retries it.</p>"
        )
    if why and state != "success":
        body.append("<ul class='why'>" + "".join(f"<li>{esc(w)}</li>" for w in why) + "</ul>")
    if row.get("traceback"):
        body.append(
            f"<details><summary>traceback</summary><pre>{esc(row['traceback'])}</pre></details>"
        )
    body.append(_figures(row))
    if case is not None:
        limit = f"{case.time_limit:g} s" if case.time_limit else "none"
        body += [
            "<h2>Instruction</h2>",
            f"<blockquote>{esc(case.instruction)}</blockquote>",
            f"<p>Time limit: {esc(limit)}; instance {esc(case.instance_name)}.</p>",
            "<h2>Formulas</h2>",
        ]
        final = row.get("final_stl")
        if final:
            ref_html, final_html = token_diff(case.reference_stl, final)
            if ref_html == final_html:
                same = "the same text"
            elif _same_formula(case.reference_stl, final):
                same = "the same formula written differently; differences highlighted"
            else:
                same = "differences highlighted"
            body += [
                f"<p>Reference STL (the checker's) and the method's final STL ({same}):</p>",
                f"<table><tr><th>reference</th><td class='stl'>{ref_html}</td></tr>",
                f"<tr><th>final</th><td class='stl'>{final_html}</td></tr></table>",
            ]
        else:
            body += [
                "<p>Reference STL (the checker's); this method wrote no STL of its own:</p>",
                f"<div class='stl'>{esc(case.reference_stl)}</div>",
            ]
    if pictures:
        caption, path = pictures[-1]
        body += [
            "<h2>Plan and execution</h2>",
            legend(n_robots),
            f"<div class='picture'><a href='{esc(path)}'><img src='{esc(path)}' "
            f"alt='{esc(caption)}'></a><p>{esc(caption)} (click for the picture alone)</p></div>",
        ]
        if len(pictures) > 1:
            body.append("<h3>Every attempt</h3><div class='attempts'>")
            body += [
                f"<figure style='display:inline-block'><a href='{esc(p)}'><img src='{esc(p)}' "
                f"alt='{esc(c)}'></a><figcaption>{esc(c)}</figcaption></figure>"
                for c, p in pictures
            ]
            body.append("</div>")
    if series:
        body += ["<h2>Reward and robustness over time</h2>", series]
    if episode is not None:
        body += ["<h2>Trace</h2>", trace_html(list(episode.get("trace") or []))]
    return page(f"{case_id} {label}", body)
