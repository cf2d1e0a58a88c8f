"""Print the measured-results table of docs/results.md from the summary.json files `evonav train` wrote.

python scripts/results_table.py out/no-obstacles out/fence out/dense out/dense-noise
"""

import json
import sys
from pathlib import Path


def main(dirs: list[str]) -> None:
    print("| scenario | learner | runs x episodes | final objective (mean +- sd over runs) | reached | greedy best |")
    print("|---|---|---|---|---|---|")
    for d in dirs:
        s = json.loads((Path(d) / "summary.json").read_text())
        for label, x in s["learners"].items():
            greedy = x["final_greedy_evaluation_mean"]
            g = "" if greedy is None or x["kind"] in ("random", "rule-based") else f"{greedy:.1f}"
            print(
                f"| {s['scenario']['name']} | {label} | {x['runs']} x {s['episodes']} | "
                f"{x['final_performance_mean']:.1f} +- {x['final_performance_std']:.1f} | "
                f"{x['final_reached_fraction']:.0%} | {g} |"
            )


if __name__ == "__main__":
    main(sys.argv[1:])
