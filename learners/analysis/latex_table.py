"""A study's results as a LaTeX table for a paper: booktabs rules, a row per point and learner, the metric's
mean with its 95% confidence interval, and the number of runs it is over.

Every cell is escaped, so a learner's label or an axis value with `_`, `%` or `&` sets as written; numbers are
rounded to a precision that follows the interval's width (two significant digits of the half-width), since
digits finer than the interval say nothing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from learners.analysis.finals import DESCRIPTIONS
from learners.analysis.study import format_value, short_path

_ESCAPES = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{",
            "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}  # fmt: skip


def escape(text: str) -> str:
    return "".join(_ESCAPES.get(c, c) for c in text)


def decimals(half_width: float | None) -> int:
    """Decimal places for a mean whose 95% half-width is `half_width`: two significant digits of it (0 to 4)."""
    if half_width is None or not math.isfinite(half_width) or half_width <= 0:
        return 2
    return max(0, min(4, 1 - math.floor(math.log10(half_width))))


def cell(row: Mapping[str, Any]) -> str:
    """`mean [low, high]`, or the mean alone below 2 runs (no interval), or a dash before any run finished."""
    if row["mean"] is None:
        return "--"
    low, high = row["ci95_low"], row["ci95_high"]
    if low is None or high is None:
        return f"{row['mean']:.2f}"
    d = decimals((high - low) / 2)
    return f"{row['mean']:.{d}f} [{low:.{d}f}, {high:.{d}f}]"


def results_latex(rows: Sequence[Mapping[str, Any]], paths: Sequence[str], metric: str, caption: str) -> str:
    """The table: a column per axis, then learner, n and `metric`; needs \\usepackage{booktabs}."""
    d = DESCRIPTIONS[metric]
    title = d.label + (f" ({d.unit})" if d.unit else "")
    head = [escape(short_path(p)) for p in paths] + ["learner", "$n$", escape(title) + r" mean [95\% CI]"]
    lines = [
        r"% needs \usepackage{booktabs}",
        r"\begin{table}[ht]",
        r"\centering",
        rf"\caption{{{escape(caption)}}}",
        r"\begin{tabular}{" + "l" * (len(paths) + 1) + "rr}",
        r"\toprule",
        " & ".join(head) + r" \\",
        r"\midrule",
    ]
    previous = None
    for r in rows:
        point = tuple(format_value(r["values"].get(p)) for p in paths)
        shown = [escape(v) for v in point] if point != previous else [""] * len(paths)  # a point's values once
        lines.append(" & ".join([*shown, escape(r["learner"]), str(r["n"]), cell(r)]) + r" \\")
        previous = point
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
    return "\n".join(lines)
