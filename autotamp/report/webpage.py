"""The parts every report page shares: the page shell, tables, the legend, a token diff.

The pages are static files that work opened straight from disk, offline:
the style sheet and the few lines of script (sorting tables, filters) are
written into each page, nothing is fetched.
"""

from __future__ import annotations

import difflib
import html
import re
from collections.abc import Iterable, Sequence

from autotamp.report.pictures import robot_color

STYLE = """
body{font-family:system-ui,sans-serif;margin:1.5em auto;max-width:1400px;padding:0 1em;
color:#222;line-height:1.4}
h1{font-size:1.6em}h2{margin-top:1.6em;border-bottom:1px solid #ddd}
table{border-collapse:collapse;margin:.6em 0}
td,th{border:1px solid #ccc;padding:3px 8px;vertical-align:top;text-align:left}
th{background:#f2f2f2}th.sort{cursor:pointer}th.sort:after{content:" \\2195";color:#999}
td.num{text-align:right;font-variant-numeric:tabular-nums}
.ok{color:#1a7f37}.fail{color:#c62828}.err{color:#8a6d00}
td.ok{background:#eef8f0}td.fail{background:#fdeeee}td.err{background:#fff7db}
.grid td{padding:2px;text-align:center;font-size:.8em}.grid td.case{text-align:left;
white-space:nowrap}.grid img{width:150px;display:block;margin:auto;border:1px solid #ddd}
.grid .why{display:block;max-width:150px;overflow:hidden;text-overflow:ellipsis;
white-space:nowrap}
.filters{position:sticky;top:0;background:#fff;padding:.5em 0;border-bottom:1px solid #ddd;
z-index:2}.filters label{margin-right:1.2em}
pre{background:#f7f7f7;padding:.6em;overflow-x:auto;white-space:pre-wrap;max-height:28em}
.stl{font-family:monospace;background:#f7f7f7;padding:.4em;word-break:break-word}
del{background:#ffd4d4;text-decoration:line-through}ins{background:#c9f2cf;text-decoration:none}
.legend{display:flex;flex-wrap:wrap;gap:1.2em;align-items:center;font-size:.9em}
.legend svg{vertical-align:middle}
.event{border-left:4px solid #ccc;padding:.2em .8em;margin:.6em 0}
.event.llm{border-color:#1f5fbf}.event.planner{border-color:#2e8b57}
.event.check{border-color:#c62828}.event.semantic{border-color:#8e44ad}
.picture img{max-width:100%;width:760px;border:1px solid #ddd}
.attempts img{width:300px;border:1px solid #ddd;margin-right:.5em}
.hidden{display:none}
"""

SCRIPT = """
function sortBy(th){const table=th.closest('table'),body=table.tBodies[0];
const i=[...th.parentNode.children].indexOf(th),dir=th.dataset.dir==='asc'?-1:1;
th.dataset.dir=dir>0?'asc':'desc';const key=r=>{const c=r.children[i];
const v=c?(c.dataset.sort??c.textContent.trim()):'';const n=parseFloat(v);
return isNaN(n)?v.toLowerCase():n};
[...body.rows].sort((a,b)=>{const x=key(a),y=key(b);
return (typeof x===typeof y?(x>y)-(x<y):(typeof x==='number'?-1:1))*dir})
.forEach(r=>body.appendChild(r))}
document.querySelectorAll('th.sort').forEach(th=>th.onclick=()=>sortBy(th));
function applyFilters(){const f=document.getElementById('failures'),
m=document.getElementById('method'),s=document.getElementById('scenario');
if(!f)return;document.querySelectorAll('section.scenario').forEach(sec=>{
sec.classList.toggle('hidden',s.value!==''&&sec.dataset.scenario!==s.value);
sec.querySelectorAll('[data-method]').forEach(c=>c.classList.toggle('hidden',
m.value!==''&&c.dataset.method!==m.value));
sec.querySelectorAll('tbody tr').forEach(r=>{const bad=[...r.querySelectorAll(
'td.fail,td.err')].some(c=>!c.classList.contains('hidden'));
r.classList.toggle('hidden',f.checked&&!bad)})})}
const q=new URLSearchParams(location.search);
if(document.getElementById('failures')){
document.getElementById('failures').checked=q.get('failures')==='1';
document.getElementById('method').value=q.get('method')||'';
document.getElementById('scenario').value=q.get('scenario')||''}
document.querySelectorAll('.filters input,.filters select').forEach(e=>
e.addEventListener("change",applyFilters));applyFilters();
document.body.dataset.ready="1";
"""


def esc(text: object) -> str:
    return html.escape(str(text), quote=True)


def page(title: str, body: Iterable[str]) -> str:
    """A whole HTML document: ``title``, the shared style, ``body``, the shared script."""
    return "\n".join(
        [
            "<!doctype html>",
            "<html lang='en'><head><meta charset='utf-8'>",
            "<meta name='viewport' content='width=device-width, initial-scale=1'>",
            f"<title>{esc(title)}</title><style>{STYLE}</style></head><body>",
            *body,
            f"<script>{SCRIPT}</script></body></html>",
        ]
    )


_LEADING_NUMBER = re.compile(r"\s*(-?\d+(?:\.\d+)?)")


def table(
    rows: Sequence[Sequence[str]],
    *,
    sortable: bool = True,
    classes: Sequence[Sequence[str]] | None = None,
    raw: bool = False,
) -> str:
    """An HTML table; ``rows[0]`` is the header. Cells starting with a number sort by it.

    ``classes`` gives each body cell its CSS class (``ok``, ``fail``, ``num``...);
    ``raw`` cells are HTML already, else they are escaped.
    """
    header, *body = rows
    sort = " class='sort'" if sortable else ""
    out = ["<table><thead><tr>", *(f"<th{sort}>{esc(h)}</th>" for h in header), "</tr></thead>"]
    out.append("<tbody>")
    for r, cells in enumerate(body):
        out.append("<tr>")
        for c, cell in enumerate(cells):
            css = classes[r][c] if classes is not None else ""
            m = _LEADING_NUMBER.match(re.sub(r"<[^>]+>", "", cell) if raw else cell)
            data = f" data-sort='{m.group(1)}'" if m else ""
            text = cell if raw else esc(cell)
            out.append(f"<td{f' class={css!r}' if css else ''}{data}>{text}</td>")
        out.append("</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def legend(n_robots: int) -> str:
    """What the pictures' marks mean, with the colour of each robot."""

    def mark(svg: str, text: str) -> str:
        return (
            f"<span><svg width='34' height='16' viewBox='0 0 34 16'>{svg}</svg> {esc(text)}</span>"
        )

    items = []
    for i in range(max(1, n_robots)):
        c = robot_color(i)
        items.append(mark(f"<rect x='2' y='3' width='30' height='10' fill='{c}'/>", f"robot {i}"))
    grey = "#555"
    items += [
        mark(
            f"<line x1='1' y1='8' x2='33' y2='8' stroke='{grey}' stroke-width='2' "
            "stroke-dasharray='7 5'/><circle cx='17' cy='8' r='3' fill='#555'/>",
            "plan (dashed, a dot per waypoint)",
        ),
        mark(
            f"<line x1='1' y1='8' x2='33' y2='8' stroke='{grey}' stroke-width='5' "
            "stroke-opacity='0.45'/>",
            "executed path (solid, translucent)",
        ),
        mark(
            f"<circle cx='17' cy='8' r='6' fill='{grey}' stroke='#000' stroke-width='2'/>",
            "start",
        ),
        mark(
            "<polygon points='17,0 25,6 22,15 12,15 9,6' fill='#555' stroke='#000'/>",
            "goal",
        ),
        mark(
            f"<circle cx='17' cy='8' r='6' fill='none' stroke='{grey}' stroke-width='2'/>",
            "where the robot ended (its size)",
        ),
        mark(
            "<circle cx='6' cy='10' r='2.5' fill='#fff' stroke='#555'/>"
            "<text x='11' y='9' font-size='9'>4s</text>",
            "time along the executed path",
        ),
        mark("<rect x='2' y='2' width='30' height='12' fill='#3c3c3c'/>", "wall / obstacle"),
    ]
    return f"<div class='legend'>{''.join(items)}</div>"


_TOKENS = re.compile(r"\w+|\s+|[^\w\s]")


def token_diff(reference: str, other: str) -> tuple[str, str]:
    """Both formulas as HTML, with the tokens one has and the other lacks highlighted.

    Tokens are words, runs of spaces and single symbols, so ``F[0,10]``
    against ``F[0,12]`` marks only the number.
    """
    a, b = _TOKENS.findall(reference), _TOKENS.findall(other)
    matcher = difflib.SequenceMatcher(a=a, b=b, autojunk=False)
    left, right = [], []
    for op, i1, i2, j1, j2 in matcher.get_opcodes():
        ta, tb = esc("".join(a[i1:i2])), esc("".join(b[j1:j2]))
        if op == "equal":
            left.append(ta)
            right.append(tb)
            continue
        if ta:
            left.append(f"<del>{ta}</del>")
        if tb:
            right.append(f"<ins>{tb}</ins>")
    return "".join(left), "".join(right)
