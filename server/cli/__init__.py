"""The `evonav` command line. Subcommands and their JSON output are kept stable: users script against them."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def parser() -> argparse.ArgumentParser:
    # Here, not at the top: the `evonav` script imports this module, and so does every worker process started
    # from it (multiprocessing runs the parent's main script again in each, as __mp_main__). The commands
    # import FastAPI, SQLAlchemy and the learners, over a second of CPU a worker would pay for nothing.
    from server.cli import evaluate, reproduce, scenarios, serve, simulate, study, train, transfer

    p = argparse.ArgumentParser(
        prog="evonav",
        description="Run, watch and compare robot-navigation learning experiments "
        "(Knudson & Tumer, Adaptive navigation for autonomous robots).",
    )
    sub = p.add_subparsers(dest="command", required=True)
    for command in (scenarios, simulate, train, transfer, study, reproduce, evaluate, serve):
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
