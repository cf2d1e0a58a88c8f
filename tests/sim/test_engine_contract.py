"""The engine contract: what both engines are built from, frozen, and read by the native engine by name."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from sim import native
from sim.engine_contract import engine_contract
from sim.native import NativeEngine
from sim.physics import World
from sim.platform import PIONEER_3DX
from sim.presets import load_preset


def test_the_contract_is_frozen_and_its_arrays_read_only() -> None:
    scenario = load_preset("dense")
    contract = engine_contract(scenario, scenario.robot())
    with pytest.raises(dataclasses.FrozenInstanceError):
        contract.drive.max_speed = 1.0  # type: ignore[misc]
    for array in (contract.geometry.ring, contract.geometry.path_sonar, contract.geometry.obstacles.circles):
        assert not array.flags.writeable
        with pytest.raises(ValueError):
            array[0] = 0


def test_the_contract_is_built_from_the_scenario_and_the_platform() -> None:
    scenario = load_preset("dense-noise")
    compact, pioneer = engine_contract(scenario, scenario.robot()), engine_contract(scenario, PIONEER_3DX)
    assert compact.task == pioneer.task and compact.noise == pioneer.noise
    assert compact.drive.max_speed == scenario.robot().max_speed_mps
    assert pioneer.drive.max_speed == PIONEER_3DX.max_speed_mps
    assert pioneer.stepping.reach > 0 and pioneer.geometry.ring.shape == (6, len(PIONEER_3DX.sonar.sonars))
    assert compact.noise.sonar_gain == scenario.noise.sonar and compact.task.max_steps == scenario.steps


@pytest.mark.skipif(not native.available(), reason=f"native engine not built: {native.unavailable_reason()}")
@pytest.mark.parametrize(("group", "missing"), [("drive", "map_speed"), ("noise", "uniform"), ("task", "goal_radius")])
def test_the_native_engine_names_a_field_it_cannot_read(group: str, missing: str) -> None:
    scenario = load_preset("dense")
    contract = engine_contract(scenario, scenario.robot())
    fields = {f.name: getattr(contract, f.name) for f in dataclasses.fields(contract)}
    part = getattr(contract, group)
    fields[group] = SimpleNamespace(
        **{f.name: getattr(part, f.name) for f in dataclasses.fields(part) if f.name != missing}
    )
    with pytest.raises(AttributeError, match=f"reads {group}.{missing}: missing"):
        NativeEngine(SimpleNamespace(**fields), World(scenario, scenario.robot()))
    assert np.isfinite(NativeEngine(contract, World(scenario, scenario.robot())).clearance(1.0, 1.0))
