"""``autotamp bench report DIR``: how long the report site of a run takes to write.

Times three passes over the run directory ``DIR`` (an ``autotamp eval --out``):
cold (every picture drawn: the pictures folder is moved aside first and put
back after), warm (pictures kept, pages and front page written again) and
``--no-pictures``. Prints pairs, seconds and milliseconds per pair, and the
size of what was written. Pictures drawn before are put back afterwards.
"""

from __future__ import annotations

import json
import shutil
import tempfile
import time
from pathlib import Path


def _size(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) if path.exists() else 0


def measure(directory: Path) -> dict[str, float]:
    from agents.eval.site import write_site
    from agents.eval.store import ResultStore

    rows = list(ResultStore(directory / "results.jsonl").rows())
    pictures = directory / "pictures"
    figures: dict[str, float] = {"pairs": len(rows)}
    with tempfile.TemporaryDirectory(dir=directory) as scratch:
        kept = Path(scratch) / "pictures"
        if pictures.exists():
            shutil.move(str(pictures), kept)
        try:
            for name, draw in (("cold", True), ("warm", True), ("no_pictures", False)):
                start = time.perf_counter()
                write_site(directory, rows, pictures=draw)
                figures[f"{name}_s"] = time.perf_counter() - start
            figures["pictures_mb"] = _size(pictures) / 1e6
            figures["pages_mb"] = (
                _size(directory / "cases") + _size(directory / "index.html")
            ) / 1e6
            figures["index_mb"] = (directory / "index.html").stat().st_size / 1e6
        finally:
            if kept.exists():
                shutil.rmtree(pictures, ignore_errors=True)
                shutil.move(str(kept), pictures)
    return figures


def main(argv: list[str] | None = None) -> int:
    from agents.bench import bench_parser

    parser = bench_parser("autotamp bench report", __doc__)
    parser.add_argument("directory", type=Path, help="the --out directory of an eval run")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if not (args.directory / "results.jsonl").exists():
        parser.error(f"no results.jsonl in {args.directory}")
    figures = measure(args.directory)
    if args.json:
        print(json.dumps(figures))
        return 0
    n = max(1, int(figures["pairs"]))
    print(f"{int(figures['pairs'])} pairs in {args.directory}")
    for name in ("cold", "warm", "no_pictures"):
        seconds = figures[f"{name}_s"]
        print(f"  {name:12s} {seconds:7.2f} s  {1000 * seconds / n:6.2f} ms per pair")
    print(
        f"  written: pictures {figures['pictures_mb']:.1f} MB, pages {figures['pages_mb']:.1f} MB "
        f"(index.html {figures['index_mb']:.2f} MB)"
    )
    return 0
