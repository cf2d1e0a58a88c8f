"""The presets (sim/presets/): the paper's experiments load and round-trip, each preset's own facts, the
registry's promises to every preset, and that a new preset with a parameter needs its own module and nothing else."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from pydantic import ValidationError

from sim import PRESETS, Scenario, load_preset
from sim.presets import PresetParameterError, preset_dict

ROOT = Path(__file__).resolve().parents[2]

# The paper's experiments; a preset added later is listed after them (and needs no line here).
PAPER_PRESETS = ["no-obstacles", "fence", "dense", "dense-noise", "density", "lab"]


def test_the_preset_list_begins_with_the_papers_experiments_in_order() -> None:
    assert list(PRESETS)[: len(PAPER_PRESETS)] == PAPER_PRESETS


@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_loads_and_round_trips_through_json(name: str) -> None:
    s = load_preset(name)
    assert isinstance(s, Scenario)
    assert s.name == name
    again = Scenario.model_validate_json(s.model_dump_json())
    assert again == s
    assert again.model_dump() == s.model_dump()
    assert Scenario.model_validate(s.model_dump()) == s


@pytest.mark.parametrize("count", [0, 1, 5, 10, 15, 20])
def test_density_preset_has_the_asked_obstacle_count(count: int) -> None:
    s = load_preset("density", obstacles=count)
    assert len(s.obstacles) == count
    assert Scenario.model_validate_json(s.model_dump_json()) == s


def test_density_layouts_are_nested() -> None:
    # Figure 10's sweep adds obstacles to the same world; it never moves the ones already there.
    layouts = [load_preset("density", obstacles=n).obstacles for n in range(21)]
    for fewer, more in zip(layouts, layouts[1:], strict=False):
        assert more[: len(fewer)] == fewer


@pytest.mark.parametrize("count", [-1, 21, 99])
def test_density_out_of_range_names_the_allowed_range(count: int) -> None:
    with pytest.raises(ValueError, match="0 to 20"):
        load_preset("density", obstacles=count)


def test_unknown_preset_names_the_allowed_ones() -> None:
    with pytest.raises(ValueError) as err:
        load_preset("maze")
    text = str(err.value)
    assert "maze" in text
    for name in PRESETS:
        assert name in text


def test_a_parameter_on_a_preset_without_parameters_is_rejected() -> None:
    with pytest.raises(ValueError, match="obstacles"):
        load_preset("dense", obstacles=5)


def test_preset_facts() -> None:
    dense, noisy, lab = load_preset("dense"), load_preset("dense-noise"), load_preset("lab")
    assert len(dense.obstacles) == 15
    assert load_preset("no-obstacles").obstacles == []
    assert dense.noise.level_at(0) == 0.0
    # dense-noise is the dense world plus noise.
    assert noisy.model_dump(exclude={"name", "description", "noise"}) == dense.model_dump(
        exclude={"name", "description", "noise"}
    )
    assert lab.platform == "pioneer-3dx"
    assert [p.label for p in lab.starts.poses] == ["A", "B", "C", "D", "E"]
    assert {ob.shape for ob in lab.obstacles} == {"square"}
    assert all(ob.side_m == pytest.approx(14 * 0.0254) for ob in lab.obstacles)
    assert load_preset("density") == load_preset("density", obstacles=15).model_copy()


def test_overrides_deep_merge_and_do_not_leak_into_later_loads() -> None:
    s = load_preset("fence", {"arena": {"width_m": 6.0}, "episode": {"duration_s": 30.0}})
    assert s.arena.width_m == 6.0
    assert s.arena.height_m == 5.0  # merged, not replaced
    assert s.episode.duration_s == 30.0
    assert s.episode.control_hz == 10.0
    assert s.steps == 300
    plain = load_preset("fence")
    assert plain.arena.width_m == 5.0
    assert plain.episode.duration_s == 60.0

    pioneer = load_preset("dense", {"platform": "pioneer-3dx"})
    assert pioneer.platform == "pioneer-3dx"
    assert pioneer.obstacles == load_preset("dense").obstacles
    assert load_preset("dense").platform == "compact"


def test_an_invalid_override_is_a_validation_error() -> None:
    with pytest.raises(ValidationError, match="destination"):
        load_preset("no-obstacles", {"destination": {"x": 9.0}})


# -- what the registry promises every preset ------------------------------------------------------------------


@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_is_one_module_with_a_parameter_model_whose_defaults_make_its_world(name: str) -> None:
    preset = PRESETS[name]
    assert preset.world(preset.Parameters()) == preset_dict(name)  # the defaults are the preset as named
    schema = preset.Parameters.schema_of()
    assert schema["additionalProperties"] is False and set(schema["properties"]) == set(preset.Parameters.model_fields)
    for field, p in schema["properties"].items():
        assert p.get("description") and "default" in p, (name, field)  # what the form and --help show
        assert load_preset(name, **{field: p["default"]}) == load_preset(name)


def test_a_bad_parameter_says_what_is_wrong_and_what_is_allowed() -> None:
    with pytest.raises(PresetParameterError) as err:
        load_preset("density", obstacles="many")
    assert err.value.problems == [("obstacles", "'many' is not an integer from 0 to 20; allowed: 0 to 20")]
    with pytest.raises(PresetParameterError, match="integer"):
        load_preset("density", strict=True, obstacles="5")  # JSON's types, exactly, from the API
    assert load_preset("density", obstacles="5") == load_preset("density", obstacles=5)  # a path, a flag


NEW_PRESET = '''
"""`corridor` (a test's preset): a wall across the arena with one gap of a chosen width."""

from pydantic import Field

from sim.presets.base import Preset, PresetParameters


class CorridorParameters(PresetParameters):
    gap_m: float = Field(0.8, ge=0.4, le=2.0, description="the width of the gap in the wall")


def world(p: CorridorParameters) -> dict:
    xs = [0.15 + 0.3 * i for i in range(17)]
    wall = [{"shape": "square", "x": x, "y": 2.5, "side_m": 0.3} for x in xs if abs(x - 2.5) > p.gap_m / 2 + 0.15]
    return {"name": "corridor", "description": "a wall with one gap", "obstacles": wall,
            "destination": {"x": 2.5, "y": 4.3},
            "starts": {"regions": [{"x_min": 0.5, "y_min": 0.4, "x_max": 4.5, "y_max": 1.2}]}}


PRESET = Preset("corridor", "a wall with one gap of a chosen width", 70, world, Parameters=CorridorParameters)
'''

# Everything that derives from a preset's parameter model, checked in a process where the preset exists.
CHECKS = """
import sim
from sim.presets import PRESETS, load_preset

assert sim.__file__.startswith(COPY) and list(PRESETS)[-1] == "corridor"
wide, narrow = load_preset("corridor", gap_m=1.6), load_preset("corridor")
assert len(wide.obstacles) < len(narrow.obstacles)

from server.routers.catalog import presets  # GET /api/presets: what the launch form draws
(corridor,) = [p for p in presets() if p.name == "corridor"]
assert corridor.parameters == ["gap_m"]
assert corridor.parameter_schema["properties"]["gap_m"] == {
    "type": "number", "minimum": 0.4, "maximum": 2.0, "default": 0.8, "description": "the width of the gap in the wall"}

from server.cli import parser  # the command line's flag
from server.cli.policies import scenario_from
args = parser().parse_args(["simulate", "--scenario", "corridor", "--gap-m", "1.6"])
assert scenario_from(args) == wide
try:
    scenario_from(parser().parse_args(["simulate", "--scenario", "corridor", "--gap-m", "3"]))
    raise AssertionError("a gap of 3 m was taken")
except ValueError as e:
    assert "gap_m" in str(e) and "0.4 to 2.0" in str(e), e

from server.live.targets import parse  # the live view's path
target = parse("network/1/preset/corridor/gap_m/1.6")
assert target.parameters == (("gap_m", 1.6),) and parse(target.path()) == target

from server.app import create_app  # the REST replay's query
query = create_app().openapi()["paths"]["/api/networks/{network_id}/replay"]["get"]["parameters"]
(gap,) = [q for q in query if q["name"] == "gap_m"]
assert gap["schema"]["anyOf"][0] == {"type": "number", "minimum": 0.4, "maximum": 2.0}

from server.schemas.experiments import ScenarioChoice  # POST /api/experiments' scenario
from server.services.scenarios import resolve_scenario
scenario, problems = resolve_scenario(ScenarioChoice(preset="corridor", parameters={"gap_m": 1.6}))
assert not problems and scenario == wide.model_dump(mode="json")
_, problems = resolve_scenario(ScenarioChoice(preset="corridor", parameters={"gap_m": 0.1}))
assert [p["loc"] for p in problems] == [["body", "scenario", "parameters", "gap_m"]], problems
print("ok")
"""


def test_a_new_preset_with_a_parameter_needs_its_own_module_and_nothing_else(tmp_path: Path) -> None:
    copy = tmp_path / "sim"
    shutil.copytree(ROOT / "sim", copy, ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "presets" / "corridor.py").write_text(NEW_PRESET)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)])}
    script = f"COPY = {str(copy)!r}\n" + CHECKS
    out = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=120)  # fmt: skip
    assert out.returncode == 0 and out.stdout.strip().endswith("ok"), out.stderr
