"""``engine``: the scene engine's command line.

Commands arrive with the features that need them (loading and validating scenes, rendering,
the interactive window); ``engine --help`` lists only those that exist.
"""

from __future__ import annotations

import argparse
import sys

from engine import __version__
from engine.core.errors import EngineError


class _OneLineParser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line and exit code 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(
        prog="engine",
        description="A 3D scene-graph engine for XML scenes (Computação Gráfica).",
    )
    parser.add_argument("--version", action="version", version=f"engine {__version__}")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    command = getattr(args, "run", None)
    if command is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        return command(args)
    except EngineError as exc:
        print(f"engine: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
