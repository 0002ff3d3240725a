"""Benchmark commands (``autotamp bench ...``): each module has ``main(argv) -> int``."""

from __future__ import annotations

import argparse
import re


def plain(text: str) -> str:
    """Docstring text for a terminal: reStructuredText's ````literal```` marks taken off."""
    return re.sub(r"``(.+?)``", r"\1", text)


def bench_parser(prog: str, doc: str | None) -> argparse.ArgumentParser:
    """The parser of a benchmark, described by its module docstring's first line, plainly."""
    return argparse.ArgumentParser(prog=prog, description=plain((doc or "").splitlines()[0]))
