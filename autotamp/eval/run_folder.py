"""The layout of a run's folder (``autotamp eval --out``): every name in it, in one place.

::

    OUT/results.jsonl                              one row per finished pair
    OUT/command.json                               every run's arguments and identity
    OUT/episodes/<scenario>/<pair>/<case>.json     a pair's trajectories and full trace
    OUT/cases/<scenario>/<pair>/<case>.html        its page in the report site
    OUT/pictures/<scenario>/<pair>/<case>.svg      its picture (``-a<k>`` per earlier attempt)
    OUT/index.html                                 the site's front page
    OUT/table.md, OUT/table.csv                    the paper's tables

``<pair>`` is :func:`pair_folder` of the method and model, ``<case>`` the
dataset index in four digits. The runner, the report site, the comparison of
runs and the benchmarks all build their paths here.
"""

from __future__ import annotations

from pathlib import Path, PurePosixPath

from agents.llm.cache import slug

RESULTS = "results.jsonl"
COMMAND = "command.json"
EPISODES = "episodes"
CASES = "cases"
PICTURES = "pictures"
INDEX = "index.html"
TABLE_MARKDOWN = "table.md"
TABLE_CSV = "table.csv"


def pair_folder(method: str, model: str | None) -> str:
    """The folder name of a (method, model)'s files under a scenario: episodes, pages, pictures."""
    return slug(f"{method}-{model or 'none'}")


def pair_stem(scenario: str, folder: str, case: int) -> str:
    """``<scenario>/<pair>/<case>``: what a pair's episode, page and pictures are named by."""
    return f"{scenario}/{folder}/{int(case):04d}"


def episode_file(scenario: str, folder: str, case: int) -> PurePosixPath:
    """A pair's episode file, relative to the run folder (what a row's ``episode`` holds)."""
    return PurePosixPath(EPISODES, f"{pair_stem(scenario, folder, case)}.json")


def page_file(stem: str) -> str:
    """A pair's page, relative to the run folder (also its link from the front page)."""
    return f"{CASES}/{stem}.html"


def picture_file(stem: str, attempt: int | None = None) -> str:
    """A pair's picture, relative to the run folder; ``attempt`` for an earlier attempt's."""
    tail = "" if attempt is None else f"-a{attempt}"
    return f"{PICTURES}/{stem}{tail}.svg"


def results_path(out: str | Path) -> Path:
    """``OUT/results.jsonl``."""
    return Path(out) / RESULTS


def has_results(out: str | Path) -> bool:
    """Whether ``out`` is a run folder (it has a results file)."""
    return results_path(out).exists()
