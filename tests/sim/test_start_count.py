"""A scenario can limit its start positions to a fixed number of places (the paper's "possible initial
conditions"), drawn once from a layout seed; the heading stays random."""

import numpy as np
import pytest
from pydantic import ValidationError

from sim import Simulator, load_preset


def test_count_limits_the_start_positions_and_keeps_the_heading_random():
    sim = Simulator(load_preset("dense", {"starts": {"count": 5}}))
    starts = [sim.starts.sample(np.random.default_rng(s)) for s in range(200)]
    positions = {(s.x, s.y) for s in starts}
    assert len(positions) == 5
    assert len({round(s.heading_deg, 6) for s in starts}) > 150
    region = sim.scenario.starts.regions[0]
    assert all(region.x_min <= x <= region.x_max and region.y_min <= y <= region.y_max for x, y in positions)


def test_the_positions_depend_on_the_layout_seed_only():
    a = Simulator(load_preset("dense", {"starts": {"count": 4}})).starts.positions
    b = Simulator(load_preset("dense", {"starts": {"count": 4}})).starts.positions
    c = Simulator(load_preset("dense", {"starts": {"count": 4, "layout_seed": 9}})).starts.positions
    assert a == b and a != c


def test_count_is_for_regions_only():
    with pytest.raises(ValidationError, match="count"):
        load_preset("lab", {"starts": {"count": 3}})
    with pytest.raises(ValidationError, match="count"):
        load_preset("dense", {"starts": {"count": 0}})
