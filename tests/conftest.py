"""Tests that need an optional extra: ``@pytest.mark.extras("module", ...)``.

Under the README's install (``pip install -e ".[dev]"``) such a test skips, and
its reason names the extra that brings the module. CI's second step installs
the extras and sets ``AUTOTAMP_REQUIRE_EXTRAS=1``: there a missing module fails
the test instead of skipping it, so no extra's test goes unrun unnoticed.
"""

from __future__ import annotations

import importlib
import os

import pytest

#: Optional modules the tests or the docs import -> (extra, requirement in that extra).
EXTRAS: dict[str, tuple[str, str]] = {
    "torch": ("rl", "torch"),
    "stable_baselines3": ("rl", "stable-baselines3"),
    "supersuit": ("rl", "supersuit"),
    "ray.rllib": ("rl", "ray[rllib]"),
    "matplotlib": ("rl", "matplotlib"),
    "anthropic": ("llm", "anthropic"),
    "pygame": ("render", "pygame"),
    "ray": ("ray", "ray"),
}


def extra_of(module: str) -> str:
    """The extra that brings ``module`` (its longest listed prefix)."""
    parts = module.split(".")
    for k in range(len(parts), 0, -1):
        name = ".".join(parts[:k])
        if name in EXTRAS:
            return EXTRAS[name][0]
    raise KeyError(f"{module!r} is in no extra; add it to tests/conftest.py's EXTRAS")


def missing_reason(modules: tuple[str, ...]) -> str | None:
    """Why these modules cannot be used here (naming the extras), or None."""
    gone = []
    for module in modules:
        try:
            importlib.import_module(module)
        except ImportError as exc:
            gone.append((module, extra_of(module), exc))
    if not gone:
        return None
    extras = sorted({extra for _, extra, _ in gone})
    what = "; ".join(f"{m}: {type(e).__name__}: {e}" for m, _, e in gone)
    return f'needs the {", ".join(extras)} extra: pip install -e ".[{",".join(extras)}]" ({what})'


def pytest_runtest_setup(item: pytest.Item) -> None:
    for marker in item.iter_markers("extras"):
        reason = missing_reason(tuple(marker.args))
        if reason is None:
            continue
        if os.environ.get("AUTOTAMP_REQUIRE_EXTRAS") == "1":
            pytest.fail(f"AUTOTAMP_REQUIRE_EXTRAS=1 but this test {reason}", pytrace=False)
        pytest.skip(reason)
