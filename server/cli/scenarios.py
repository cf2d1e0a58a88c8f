"""`evonav scenarios`: the presets, one line each."""

from __future__ import annotations

import argparse
import json

from sim import PRESETS


def add_parser(sub) -> None:
    p = sub.add_parser("scenarios", help="list the preset scenarios (the paper's experiments)")
    p.add_argument(
        "--json", action="store_true", help="one JSON array of {name, summary, parameters, parameter_schema}"
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.json:
        rows = [
            {"name": p.name, "summary": p.summary, "parameters": list(p.Parameters.model_fields),
             "parameter_schema": p.Parameters.schema_of()}
            for p in PRESETS.values()
        ]  # fmt: skip
        print(json.dumps(rows))
        return 0
    width = max(len(n) for n in PRESETS)
    for p in PRESETS.values():
        own = ", ".join(f"--{n.replace('_', '-')} ({p.Parameters.allowed(n)})" for n in p.Parameters.model_fields)
        print(f"{p.name:<{width}}  {p.summary}" + (f"  [{own}]" if own else ""))
    return 0
