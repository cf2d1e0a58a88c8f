"""The `evonav` command line. Subcommands and their JSON output are kept stable: users script against them."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from server.cli import evaluate, reproduce, scenarios, serve, simulate, study, train, transfer

COMMANDS = (scenarios, simulate, train, transfer, study, reproduce, evaluate, serve)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="evonav",
        description="Run, watch and compare robot-navigation learning experiments "
        "(Knudson & Tumer, Adaptive navigation for autonomous robots).",
    )
    sub = p.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, FileNotFoundError) as e:
        print(f"evonav: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("evonav: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
