"""``autotamp bench report DIR``: how long the report site of a run takes to write.

Times three passes over the run directory ``DIR`` (an ``autotamp eval --out``):
cold (every picture drawn: the pictures folder is moved aside first and put
back after), warm (pictures kept, pages and front page written again) and
``--no-pictures``. Prints pairs, seconds and milliseconds per pair, and the
size of what was written. Pictures drawn before are put back afterwards.

``--pairs N`` times a run of N pairs grown from ``DIR``'s (in a scratch
copy): its pairs repeated over the other cases of their scenarios, each copy
a real episode of ``DIR`` drawn on another case's map. It is how a 1,600-pair
site is timed without running 1,600 pairs first.
"""

from __future__ import annotations

import json
import shutil
import tempfile
import time
from pathlib import Path

from autotamp.bench import bench_parser
from autotamp.eval import run_folder
from autotamp.eval.run_folder import episode_file, pair_folder, results_path
from autotamp.eval.store import ResultStore, settled
from autotamp.report.site import write_site
from autotamp_envs import dataset


def _size(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) if path.exists() else 0


def grow(directory: Path, n: int, into: Path) -> int:
    """Writes into ``into`` a run of up to ``n`` pairs made of ``directory``'s episodes."""
    rows = [r for r in settled(ResultStore(results_path(directory)).rows())]
    rows = [r for r in rows if r.get("episode") and (directory / r["episode"]).exists()]
    if not rows:
        raise ValueError(f"no episodes in {directory} to grow a run from")
    cases = {s: dataset.load(s) for s in {r["scenario"] for r in rows}}
    used: dict[tuple, int] = {}
    store = ResultStore(results_path(into))
    made = 0
    for k in range(20 * n):
        if made == n:
            break
        row = rows[k % len(rows)]
        column = (row["scenario"], row["method"], row.get("model"))
        index = used.get(column, 0)
        if index >= len(cases[row["scenario"]]):
            continue
        used[column] = index + 1
        folder = pair_folder(row["method"], row.get("model"))
        episode = episode_file(row["scenario"], folder, index)
        (into / episode).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(directory / row["episode"], into / episode)
        case_id = cases[row["scenario"]][index].id
        store.append({**row, "case": index, "case_id": case_id, "episode": str(episode)})
        made += 1
    return made


def measure(directory: Path) -> dict[str, float]:
    rows = list(ResultStore(results_path(directory)).rows())
    pictures = directory / run_folder.PICTURES
    figures: dict[str, float] = {"pairs": len(rows)}
    with tempfile.TemporaryDirectory(dir=directory) as scratch:
        kept = Path(scratch) / run_folder.PICTURES
        if pictures.exists():
            shutil.move(str(pictures), kept)
        try:
            for name, draw in (("cold", True), ("warm", True), ("no_pictures", False)):
                start = time.perf_counter()
                write_site(directory, rows, pictures=draw)
                figures[f"{name}_s"] = time.perf_counter() - start
            figures["pictures_mb"] = _size(pictures) / 1e6
            figures["pages_mb"] = (
                _size(directory / run_folder.CASES) + _size(directory / run_folder.INDEX)
            ) / 1e6
            figures["index_mb"] = (directory / run_folder.INDEX).stat().st_size / 1e6
        finally:
            if kept.exists():
                shutil.rmtree(pictures, ignore_errors=True)
                shutil.move(str(kept), pictures)
    return figures


def main(argv: list[str] | None = None) -> int:
    parser = bench_parser("autotamp bench report", __doc__)
    parser.add_argument("directory", type=Path, help="the --out directory of an eval run")
    parser.add_argument(
        "--pairs", type=int, help="time a run of this many pairs grown from DIR's episodes"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if not run_folder.has_results(args.directory):
        parser.error(f"no {run_folder.RESULTS} in {args.directory}")
    if args.pairs is not None and args.pairs < 1:
        parser.error(f"--pairs must be at least 1, not {args.pairs}")
    if args.pairs is None:
        figures = measure(args.directory)
    else:
        with tempfile.TemporaryDirectory() as scratch:
            made = grow(args.directory, args.pairs, Path(scratch))
            print(f"a run of {made} pairs grown from the episodes of {args.directory}")
            figures = measure(Path(scratch))
    if args.json:
        print(json.dumps(figures))
        return 0
    n = max(1, int(figures["pairs"]))
    print(f"{int(figures['pairs'])} pairs" + ("" if args.pairs else f" in {args.directory}"))
    for name in ("cold", "warm", "no_pictures"):
        seconds = figures[f"{name}_s"]
        print(f"  {name:12s} {seconds:7.2f} s  {1000 * seconds / n:6.2f} ms per pair")
    print(
        f"  written: pictures {figures['pictures_mb']:.1f} MB, pages {figures['pages_mb']:.1f} MB "
        f"(index.html {figures['index_mb']:.2f} MB)"
    )
    return 0
