"""Record the replay directory ``examples/replay``: an LLM run, without an LLM.

A scripted "LLM" (model name ``scripted-reference``) answers every translation
with the case's reference formula and keeps it in AutoTAMP's semantic check, so
the directory holds real prompts and well-formed answers of two translator
methods on a few cases of every scenario. Anyone can then replay it through the
evaluation, with no key and no cost::

    python examples/record_replay.py            # re-record (after a prompt changes)
    autotamp eval --method translate,autotamp --cases ::150 --llm replay:examples/replay \\
        --planner-expansions 4000 --out runs/replay

The planner runs on a work budget (``--planner-expansions``), here and in the
replay: AutoTAMP's semantic check shows the model the plan, so a plan that
changed with the machine's load would change the prompt and miss its answer.

The scores it gives are the planner's upper bound for a perfect translator,
not any real model's. Re-recording leaves the file of every answer that did
not change untouched (a new timing alone is no change), so a prompt edit shows
up in version control as exactly the answers it changed.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from pathlib import Path

from agents import make_agent
from agents.episode import make_env, run_episode
from agents.llm import CachedClient, ScriptedClient
from autotamp_envs import dataset
from planners.stl import parse, to_preorder

HERE = Path(__file__).resolve().parent
METHODS = ("translate", "autotamp")
SLICE = slice(None, None, 150)
MODEL = "scripted-reference"
#: The planner's work budget, recording and replaying (``autotamp eval --planner-expansions``).
EXPANSIONS = 4000


def reference_answers(reference_stl: str):
    """Answers for one case: the reference formula, then "correct" in every check round."""
    stl = f"STL: {to_preorder(parse(reference_stl))}"

    def answer(request) -> str:
        first = len(request.messages) == 1
        return f"The formula:\n{stl}" if first else f"Verdict: correct\n{stl}"

    return answer


#: Fields of a recorded completion that differ between two recordings of the same answer.
VOLATILE = ("latency_s",)


def _answer(path: Path) -> dict:
    entry = json.loads(path.read_text())
    for field in VOLATILE:
        entry.get("completion", {}).pop(field, None)
    return entry


def sync(fresh: Path, directory: Path) -> dict[str, int]:
    """Makes ``directory`` hold ``fresh``'s answers, rewriting only the files that changed."""
    counts = {"written": 0, "unchanged": 0, "removed": 0}
    wanted = {p.relative_to(fresh) for p in fresh.rglob("*.json")}
    for rel in sorted(wanted):
        old, new = directory / rel, fresh / rel
        if old.exists() and _answer(old) == _answer(new):
            counts["unchanged"] += 1
            continue
        old.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(new, old)
        counts["written"] += 1
    if directory.exists():
        for path in directory.rglob("*.json"):
            if path.relative_to(directory) not in wanted:
                path.unlink()
                counts["removed"] += 1
    return counts


def record(directory: Path) -> int:
    pairs = 0
    for scenario in dataset.counts():
        for case in dataset.load(scenario)[SLICE]:
            for method in METHODS:
                client = ScriptedClient(reference_answers(case.reference_stl), model=MODEL)
                # The same agent and environment settings as `autotamp eval`'s workers.
                agent = make_agent(
                    method,
                    llm=CachedClient(client, directory),
                    seed=0,
                    planner_options={"max_expansions": EXPANSIONS},
                )
                outcome = run_episode(agent, make_env(scenario, agent), case=case.index, seed=0)
                pairs += 1
                print(f"{case.id:28s} {method:10s} success={outcome['success']}")
    return pairs


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=HERE / "replay")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        n = record(Path(scratch))
        counts = sync(Path(scratch), args.out)
    print(
        f"recorded {n} pairs into {args.out}: {counts['written']} answers written, "
        f"{counts['unchanged']} unchanged (left untouched), {counts['removed']} removed"
    )
