"""One colour per learner, everywhere a learner is drawn: the dashboard (served by GET /api/learners), the
command line's figures, the reproduction's and the server's downloadable figures.

Colours follow the learner's kind, not its position in an experiment, so neuro-evolution is the same red on
every page and in every file. A label that is no kind (a learner posted as "ne-fast") takes the next colour of
matplotlib's tab10 cycle that no kind uses, by its position.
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
