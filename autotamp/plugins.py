"""``--plugin MODULE``: the option every command that takes ``--scenario`` shares.

A plugin registers scenarios of its own at import
(:func:`autotamp_envs.registry.load_plugins`), so it must be imported before a
command lists or checks its scenario names: :func:`preload_plugins` reads the
option out of the raw arguments first, then the command builds its full parser.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

HELP = (
    "import this module or .py file first (and in every worker): it may register scenarios "
    "of its own with autotamp_envs.register_scenario (repeatable, or comma-separated)"
)


def add_plugin_option(parser: argparse.ArgumentParser) -> None:
    """Adds ``--plugin MODULE`` (repeatable) to a command's parser."""
    parser.add_argument("--plugin", action="append", default=[], metavar="MODULE", help=HELP)


def plugin_names(values: Sequence[str]) -> list[str]:
    """The plugins of repeated and comma-separated ``--plugin`` values, in order."""
    return [name.strip() for value in values for name in value.split(",") if name.strip()]


def preload_plugins(argv: Sequence[str] | None, prog: str) -> list[str] | None:
    """Imports the plugins named in ``argv`` (default: the process's arguments); ``None``
    (after a one-line error) when one fails."""
    early = argparse.ArgumentParser(add_help=False)
    add_plugin_option(early)
    known, _ = early.parse_known_args(list(sys.argv[1:] if argv is None else argv))
    plugins = plugin_names(known.plugin)
    if not plugins:
        return plugins
    # Imported here, not at the top: the parser of every command (``autotamp --help`` too)
    # adds this option, and the scenario registry costs ~0.5 s of imports it rarely needs.
    from autotamp_envs.registry import load_plugins

    try:
        load_plugins(plugins)
    except ImportError as error:
        print(f"{prog}: --plugin: {error}", file=sys.stderr)
        return None
    return plugins
