"""One colour per learner, everywhere a learner is drawn: the dashboard (served by GET /api/learners), the
command line's figures, the reproduction's and the server's downloadable figures.

Colours follow the learner's kind, not its position in an experiment, so neuro-evolution is the same red on
every page and in every file. A second learner of one kind (neuro-evolution at two mutation rates), or a label
whose kind is unknown, takes the next of the other colours: matplotlib's tab10 without the kinds' own.
"""

from __future__ import annotations

LEARNER_COLOURS = {
    "rule-based": "#1f77b4",
    "neuroevolution": "#d62728",
    "policy-gradient": "#2ca02c",
    "random": "#7f7f7f",
}
# tab10 without the four above: distinct from them and from each other
OTHER_COLOURS = ("#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf")


def learner_colour(kind: str, index: int = 0) -> str:
    """The colour of a learner of `kind` (or, for a label that is no kind, of the index-th such)."""
    return LEARNER_COLOURS.get(kind) or OTHER_COLOURS[index % len(OTHER_COLOURS)]


def learner_colours(learners: list[tuple[str, str]]) -> dict[str, str]:
    """A colour for each (label, kind) of one chart: the first learner of each kind its kind's, every other the
    next of OTHER_COLOURS, so no two lines of a chart share one. The dashboard's rule too (web/lib/palette.js)."""
    colours: dict[str, str] = {}
    taken: set[str] = set()
    others = 0
    for label, kind in learners:
        own = LEARNER_COLOURS.get(kind)
        if own is not None and kind not in taken:
            colours[label] = own
            taken.add(kind)
        else:
            colours[label] = OTHER_COLOURS[others % len(OTHER_COLOURS)]
            others += 1
    return colours
