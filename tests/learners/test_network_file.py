"""Network files (JSON, NPZ, ONNX): exact round trips, ONNX numerics, clear errors on bad files."""

from __future__ import annotations

import io
import json
from datetime import UTC, datetime

import numpy as np
import onnx
import pytest

from learners.algorithms import network_file as nf
from learners.algorithms.mlp import MLPArchitecture, MLPPolicy, forward_pass, init_params, scale_inputs
from learners.algorithms.network_file import Network, NetworkFileError, Provenance
from sim.policy import N_PATHS, PathState


@pytest.fixture
def arch() -> MLPArchitecture:
    return MLPArchitecture(hidden=10, distance_scale_m=4.0)


@pytest.fixture
def params(arch) -> np.ndarray:
    # awkward float64 values: full mantissas, tiny and large magnitudes
    rng = np.random.default_rng(42)
    p = init_params(arch, rng) * 3
    p[0], p[1] = 1e-300, -7.123456789012345e12
    return p


@pytest.fixture
def net(arch, params) -> Network:
    return Network.from_params(
        arch,
        params,
        provenance=Provenance(
            scenario="dense",
            platform={"name": "compact", "radius_m": 0.15},
            learner="neuro-evolution",
            learner_params={"population": 20, "epsilon": 0.1},
            seed=7,
            episodes=2000,
            evonav_version="0.1.0",
            created_at=datetime(2024, 5, 1, 12, 30, tzinfo=UTC),
            run_index=3,  # extra fields are kept
        ),
    )


def _bit_equal(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype == np.float64 and a.tobytes() == b.tobytes()


# --- round trips -------------------------------------------------------------------------------


def test_json_round_trip_is_exact(net, params):
    back = nf.loads_json(nf.dumps_json(net))
    assert back == net
    assert _bit_equal(back.to_mlp()[1], params)
    assert back.provenance.run_index == 3


def test_npz_round_trip_is_exact(net, params):
    back = nf.loads_npz(nf.dumps_npz(net))
    assert back == net
    assert _bit_equal(back.to_mlp()[1], params)


def test_onnx_round_trip_is_exact_to_float32(net, params):
    back = nf.loads_onnx(nf.to_onnx(net))
    arch, p = back.to_mlp()
    assert arch == net.to_mlp()[0]
    np.testing.assert_array_equal(p, params.astype(np.float32).astype(np.float64))
    # everything but the weights survives exactly
    assert back.model_dump(exclude={"weights"}) == net.model_dump(exclude={"weights"})


@pytest.mark.parametrize("suffix", [".json", ".npz", ".onnx"])
def test_files_on_disk_dispatch_on_suffix(tmp_path, net, suffix):
    path = tmp_path / f"net{suffix}"
    nf.save(net, path)
    back = nf.load(path)
    specific = {".json": nf.load_json, ".npz": nf.load_npz, ".onnx": nf.load_onnx}[suffix]
    assert specific(path) == back
    if suffix != ".onnx":
        assert back == net


def test_format_specific_savers(tmp_path, net):
    nf.save_json(net, tmp_path / "a.json")
    nf.save_npz(net, tmp_path / "a.npz")
    nf.save_onnx(net, tmp_path / "a.onnx")
    assert nf.load_json(tmp_path / "a.json") == nf.load_npz(tmp_path / "a.npz") == net
    assert nf.load_onnx(tmp_path / "a.onnx").architecture == net.architecture


@pytest.mark.parametrize("fmt", nf.FORMATS)
def test_bytes_api_sniffs_the_format(net, fmt):
    data = nf.dumps(net, fmt)
    assert nf.sniff_format(data) == fmt
    assert nf.loads(data).architecture == net.architecture
    assert nf.loads(data, fmt).input_scaling == net.input_scaling


def test_provenance_is_optional(arch, params):
    bare = Network.from_params(arch, params)
    assert bare.provenance is None
    assert nf.loads_json(nf.dumps_json(bare)) == bare
    assert nf.loads_npz(nf.dumps_npz(bare)) == bare
    assert nf.loads_onnx(nf.to_onnx(bare)).provenance is None


def test_provenance_current_stamps_version_and_time():
    p = Provenance.current(seed=1)
    assert p.evonav_version and p.created_at is not None and p.seed == 1


def test_distance_scale_belongs_to_the_network(params):
    net = Network.from_params(MLPArchitecture(distance_scale_m=5.5), params)
    assert nf.loads_json(nf.dumps_json(net)).to_mlp()[0].distance_scale_m == 5.5


def test_json_is_self_describing(net):
    doc = json.loads(nf.dumps_json(net))
    assert doc["format"] == nf.FORMAT_NAME and doc["format_version"] == nf.FORMAT_VERSION
    assert [la["activation"] for la in doc["architecture"]["layers"]] == ["sigmoid", "sigmoid"]
    assert doc["input_scaling"] == {"distance_scale_m": 4.0, "heading_scale_deg": 180.0}
    assert "divided by input_scaling.distance_scale_m" in doc["inputs"][0]["definition"]
    assert "destination bearing" in doc["inputs"][1]["definition"]
    assert "greatest quality" in doc["output"]["definition"]
    assert np.shape(doc["weights"][0]["kernel"]) == (2, 10)
    assert np.shape(doc["weights"][1]["kernel"]) == (10, 1)


def test_network_gives_back_a_policy(net, arch, params):
    state = PathState(distance=np.linspace(0, 5, N_PATHS), heading_diff=np.linspace(-180, 179, N_PATHS))
    policy = net.policy()
    assert isinstance(policy, MLPPolicy)
    assert policy.choose_path(state) == MLPPolicy(arch, params).choose_path(state)


# --- ONNX numerics -----------------------------------------------------------------------------


def test_onnx_model_passes_the_checker(net):
    model = onnx.load_model_from_string(nf.to_onnx(net))
    onnx.checker.check_model(model, full_check=True)
    assert "RAW" in model.doc_string
    assert model.graph.input[0].name == "state"
    assert [o.name for o in model.graph.output] == ["quality", "quality_logit"]


def test_onnxruntime_on_a_raw_360_state_matches_numpy():
    ort = pytest.importorskip("onnxruntime")
    rng = np.random.default_rng(1)
    arch = MLPArchitecture(hidden=10, distance_scale_m=4.0)
    for _ in range(5):
        params = init_params(arch, rng) * 3
        net = Network.from_params(arch, params)
        raw = np.stack([rng.uniform(0, 6, N_PATHS), rng.uniform(-180, 180, N_PATHS)], axis=1).astype(np.float32)
        raw[:4] = [[0, -180], [4, 0], [5.5, 179.9], [100, -90]]  # edges: clip, symmetric heading
        session = ort.InferenceSession(nf.to_onnx(net), providers=["CPUExecutionProvider"])
        quality, logit = session.run(None, {"state": raw})
        assert quality.shape == (N_PATHS, 1)
        raw64 = raw.astype(np.float64)
        ref = forward_pass(arch, params, scale_inputs(arch, raw64[:, 0], raw64[:, 1]))
        np.testing.assert_allclose(quality[:, 0], ref.output, atol=1e-5)
        np.testing.assert_allclose(logit[:, 0], ref.preactivation, atol=1e-4)


# --- malformed and incompatible files ----------------------------------------------------------


def _doc(net: Network) -> dict:
    return json.loads(nf.dumps_json(net))


def _bad(doc_or_text, match: str) -> None:
    text = doc_or_text if isinstance(doc_or_text, str) else json.dumps(doc_or_text)
    with pytest.raises(NetworkFileError, match=match):
        nf.loads_json(text)


def test_error_is_a_value_error():
    assert issubclass(NetworkFileError, ValueError)


def test_not_json():
    _bad("{not json", "not JSON")
    with pytest.raises(NetworkFileError, match="UTF-8"):
        nf.loads_json(b"\xff\xfe{")
    _bad("[1, 2]", "expected a JSON object")


def test_wrong_format_name(net):
    doc = _doc(net)
    doc["format"] = "keras"
    _bad(doc, "not an evonav network file: format is 'keras'")
    del doc["format"]
    _bad(doc, "format is None")


@pytest.mark.parametrize("version", [2, 0, "1", True])
def test_unsupported_version(net, version):
    doc = _doc(net)
    doc["format_version"] = version
    _bad(doc, "unsupported format_version")


def test_wrong_weight_shapes(net):
    doc = _doc(net)
    doc["weights"][0]["kernel"] = doc["weights"][0]["kernel"][:1]
    _bad(doc, r"layer 'hidden' kernel has shape \(1, 10\); the architecture needs \(2, 10\)")
    doc = _doc(net)
    doc["weights"][1]["bias"] = [0.1, 0.2]
    _bad(doc, r"layer 'output' bias has shape \(1, 2\)")
    doc = _doc(net)
    doc["architecture"]["layers"][0]["units"] = 9
    _bad(doc, r"layer 'hidden' kernel has shape \(2, 10\); the architecture needs \(2, 9\)")
    doc = _doc(net)
    doc["weights"][0]["kernel"][1].append(0.5)
    _bad(doc, "ragged")


def test_non_finite_weights(net):
    doc = _doc(net)
    doc["weights"][0]["bias"][3] = float("nan")
    _bad(json.dumps(doc), "non-finite")  # json.dumps writes NaN, json.loads reads it back
    doc["weights"][0]["bias"][3] = float("inf")
    _bad(json.dumps(doc), "non-finite")


def test_unknown_activation(net):
    doc = _doc(net)
    doc["architecture"]["layers"][0]["activation"] = "relu"
    _bad(doc, "layer 'hidden': unknown activation 'relu'")


def test_unsupported_architecture(net):
    doc = _doc(net)
    doc["architecture"]["layers"].append({"name": "extra", "units": 1, "activation": "sigmoid"})
    _bad(doc, "one hidden layer")
    doc = _doc(net)
    doc["architecture"]["n_inputs"] = 3
    _bad(doc, "2 inputs")


def test_missing_and_mistyped_fields(net):
    doc = _doc(net)
    del doc["weights"]
    _bad(doc, "weights: Field required")
    doc = _doc(net)
    doc["weights"][0]["kernel"][0][0] = "0.5"
    _bad(doc, r"weights\.0\.kernel\.0\.0: Input should be a valid number")
    doc = _doc(net)
    doc["input_scaling"]["distance_scale_m"] = -1
    _bad(doc, "distance_scale_m")
    doc = _doc(net)
    doc["input_scaling"]["heading_scale_deg"] = 90
    _bad(doc, "heading_scale_deg")
    doc = _doc(net)
    doc["surprise"] = 1
    _bad(doc, "surprise: Extra inputs are not permitted")


def test_bad_npz_files(net):
    with pytest.raises(NetworkFileError, match="not a readable NPZ"):
        nf.loads_npz(b"PK\x03\x04 definitely not a zip")
    buf = io.BytesIO()
    np.savez(buf, something=np.zeros(3))
    with pytest.raises(NetworkFileError, match="no 'metadata'"):
        nf.loads_npz(buf.getvalue())
    good = dict(np.load(io.BytesIO(nf.dumps_npz(net))))
    for key, value, match in [
        ("layer0_kernel", None, "missing array 'layer0_kernel'"),
        ("layer0_kernel", np.zeros((2, 10), dtype=np.int64), "must be a 2-D float array"),
        ("layer1_bias", np.zeros((1, 1)), "must be a 1-D float array"),
        ("layer0_kernel", np.zeros((3, 10)), r"kernel has shape \(3, 10\)"),
    ]:
        arrays = dict(good)
        if value is None:
            del arrays[key]
        else:
            arrays[key] = value
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        with pytest.raises(NetworkFileError, match=match):
            nf.loads_npz(buf.getvalue(), source="upload.npz")


def test_bad_onnx_files(net):
    with pytest.raises(NetworkFileError):
        nf.loads_onnx(b"\x00\x01garbage\xff" * 10)
    model = onnx.load_model_from_string(nf.to_onnx(net))
    del model.metadata_props[:]
    with pytest.raises(NetworkFileError, match="no evonav.network metadata"):
        nf.loads_onnx(model.SerializeToString())
    model = onnx.load_model_from_string(nf.to_onnx(net))
    model.graph.initializer.pop()
    with pytest.raises(NetworkFileError, match="missing initializer output.bias"):
        nf.loads_onnx(model.SerializeToString())


def test_unknown_suffix_and_format(tmp_path, net):
    with pytest.raises(NetworkFileError, match="unknown network file type '.h5'"):
        nf.save(net, tmp_path / "net.h5")
    with pytest.raises(NetworkFileError, match="unknown network format 'yaml'"):
        nf.loads(b"{}", "yaml")


def test_errors_name_the_source(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text("{}")
    with pytest.raises(NetworkFileError, match="broken.json"):
        nf.load(path)
