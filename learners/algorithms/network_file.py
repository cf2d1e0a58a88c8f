"""Network files: the learned path-quality networks (section 2.3) users download and put on robots.

Section 5 of the paper moves a network trained on one robot onto a different one unchanged; these
files are how that happens here. A file says, in data and in plain words, everything a robot needs
to run it without evonav: the architecture, the weights, how to scale the two inputs, and what they
and the output mean.

Three encodings of the same `Network`:

- JSON (`save_json` / `dumps_json`): the canonical, human-readable document. Floats are written with
  Python's shortest round-trip repr, so float64 weights survive exactly.
- NPZ (`save_npz` / `dumps_npz`): float64 arrays ``layer{i}_kernel`` / ``layer{i}_bias`` plus
  ``metadata``, the JSON document without its weights. Exact.
- ONNX (`save_onnx` / `to_onnx`): a float32 graph that takes the RAW state, ``state`` [N, 2] =
  (distance_m, heading_diff_deg) per path, does the input scaling inside the graph and outputs
  ``quality`` [N, 1] (and ``quality_logit`` [N, 1], the output pre-activation, whose argmax is
  the same path but never saturates into ties). A robot feeds its 360 x 2 state directly. Weights
  are read back from the graph's initializers, so a round trip is exact up to float32 rounding.

Every loader raises `NetworkFileError` (a ValueError) naming what is wrong.
"""

from __future__ import annotations

import io
import json
import math
import zipfile
from datetime import UTC, datetime
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, StrictFloat, ValidationError, model_validator

from learners.algorithms.mlp import MLPArchitecture, MLPPolicy, pack, unpack
from learners.algorithms.network_inputs import HEADING_SCALE_DEG
from learners.algorithms.version import evonav_version

FORMAT_NAME = "evonav.path-quality-network"
FORMAT_VERSION = 1
SUPPORTED_VERSIONS = (1,)
SUPPORTED_ACTIVATIONS = ("sigmoid",)
FORMATS = ("json", "npz", "onnx")
MEDIA_TYPES = MappingProxyType(
    {"json": "application/json", "npz": "application/octet-stream", "onnx": "application/onnx"}
)
ONNX_OPSET = 13  # old enough for the onnxruntime builds found on small robot computers
ONNX_IR_VERSION = 7  # the IR version that goes with opset 13
_ONNX_ACTIVATIONS = MappingProxyType({"sigmoid": "Sigmoid"})
_META_PREFIX = "evonav."


class NetworkFileError(ValueError):
    """A network file is malformed or incompatible with this version of evonav."""


# --- the document ---------------------------------------------------------------------------------

DESCRIPTION = (
    "Path-quality network for the 360-path navigation of Knudson & Tumer, 'Adaptive navigation for "
    "autonomous robots', section 2.3. Each control step, evaluate the network once per candidate "
    "path (evonav uses 360 paths; path i heads i degrees counter-clockwise from the robot's nose) "
    "on that path's two inputs, and drive along the path of greatest quality. Evaluation: x = the "
    "two scaled inputs; h = sigmoid(x @ hidden.kernel + hidden.bias); quality = sigmoid(h @ "
    "output.kernel + output.bias). The ONNX export of this network takes the RAW per-path state, "
    "rows of (distance_m, heading_diff_deg), and does the input scaling inside the graph."
)

PARAMETER_LAYOUT = (
    "evonav's flat parameter vector (length 4H+1) is hidden.kernel (2 x H, row-major: row 0 weighs "
    "input 0, row 1 input 1), then hidden.bias (H), then output.kernel[:, 0] (H), then output.bias "
    "(1)."
)


class Quantity(BaseModel):
    """A plain-words definition of one network input or output."""

    model_config = ConfigDict(frozen=True)

    name: str
    unit: str = Field(description="unit of the raw quantity before scaling")
    definition: str


INPUTS = (
    Quantity(
        name="distance",
        unit="m",
        definition=(
            "input 0: distance to the nearest object on the candidate path, metres (beyond sensor "
            "range: the sensor's range), divided by input_scaling.distance_scale_m and clipped to "
            "[0, 1]"
        ),
    ),
    Quantity(
        name="heading_diff",
        unit="deg",
        definition=(
            "input 1: absolute difference between the candidate path's heading and the "
            "vehicle-relative destination bearing, degrees, wrapped to [-180, 180) before taking "
            "the absolute value, divided by input_scaling.heading_scale_deg (180) and clipped to "
            "[0, 1]: 0 points straight at the destination, 1 directly away"
        ),
    ),
)

OUTPUT = Quantity(
    name="quality",
    unit="1",
    definition=(
        "path quality in [0, 1]; the robot drives along the path of greatest quality, at a speed "
        "that rises with that quality (evonav: full speed from 0.9)"
    ),
)


class LayerSpec(BaseModel):
    model_config = ConfigDict(frozen=True)

    name: str
    units: int = Field(ge=1, le=1024)
    activation: str


class Architecture(BaseModel):
    """Layers in evaluation order; each is activation(previous @ kernel + bias)."""

    model_config = ConfigDict(frozen=True)

    type: str = "mlp"
    n_inputs: int = 2
    layers: list[LayerSpec]


class LayerWeights(BaseModel):
    """One layer's weights: kernel has shape (inputs of the layer, units), bias (units,)."""

    model_config = ConfigDict(frozen=True)

    layer: str
    kernel: list[list[StrictFloat]]
    bias: list[StrictFloat]


class InputScaling(BaseModel):
    model_config = ConfigDict(frozen=True)

    distance_scale_m: float = Field(gt=0, allow_inf_nan=False)
    heading_scale_deg: float = HEADING_SCALE_DEG


class Provenance(BaseModel):
    """Where a network came from. Every field is optional; extra fields are kept."""

    model_config = ConfigDict(extra="allow", frozen=True)

    scenario: str | dict[str, Any] | None = None
    platform: str | dict[str, Any] | None = None
    learner: str | None = None
    learner_params: dict[str, Any] | None = None
    seed: int | None = None
    episodes: int | None = None
    evonav_version: str | None = None
    created_at: datetime | None = None

    @classmethod
    def current(cls, **fields: Any) -> Provenance:
        """Provenance stamped with this evonav's version and the current UTC time (unless given)."""
        fields.setdefault("evonav_version", evonav_version())
        fields.setdefault("created_at", datetime.now(UTC))
        return cls(**fields)


class Network(BaseModel):
    """A self-describing path-quality network: the JSON document (NPZ and ONNX carry the same)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    format: str = FORMAT_NAME
    format_version: int = FORMAT_VERSION
    description: str = DESCRIPTION
    architecture: Architecture
    input_scaling: InputScaling
    inputs: tuple[Quantity, ...] = INPUTS
    output: Quantity = OUTPUT
    parameter_layout: str = PARAMETER_LAYOUT
    weights: list[LayerWeights]
    provenance: Provenance | None = None

    @model_validator(mode="after")
    def _compatible(self) -> Network:
        _check_header(self.format, self.format_version)
        arch = self.architecture
        if arch.type != "mlp" or arch.n_inputs != 2:
            raise ValueError(
                f"unsupported architecture type={arch.type!r} n_inputs={arch.n_inputs}: "
                "this evonav runs 'mlp' networks with 2 inputs"
            )
        names = [layer.name for layer in arch.layers]
        if len(arch.layers) != 2 or arch.layers[1].units != 1:
            raise ValueError(
                f"unsupported layers {names} with units {[la.units for la in arch.layers]}: this "
                "evonav runs one hidden layer and a single-unit output layer (2 -> H -> 1)"
            )
        for layer in arch.layers:
            if layer.activation not in SUPPORTED_ACTIVATIONS:
                raise ValueError(
                    f"layer {layer.name!r}: unknown activation {layer.activation!r} "
                    f"(supported: {', '.join(SUPPORTED_ACTIVATIONS)})"
                )
        if self.input_scaling.heading_scale_deg != HEADING_SCALE_DEG:
            raise ValueError(
                f"input_scaling.heading_scale_deg is {self.input_scaling.heading_scale_deg}; "
                f"this evonav only supports {HEADING_SCALE_DEG}"
            )
        if len(self.inputs) != 2:
            raise ValueError(f"expected 2 input definitions, got {len(self.inputs)}")
        if len(self.weights) != len(arch.layers):
            raise ValueError(f"architecture has {len(arch.layers)} layers but weights has {len(self.weights)} entries")
        fan_in = arch.n_inputs
        for layer, w in zip(arch.layers, self.weights, strict=True):
            if w.layer != layer.name:
                raise ValueError(f"weights for layer {w.layer!r} where {layer.name!r} was expected")
            _check_matrix(f"layer {layer.name!r} kernel", w.kernel, (fan_in, layer.units))
            _check_matrix(f"layer {layer.name!r} bias", [w.bias], (1, layer.units))
            fan_in = layer.units
        return self

    # -- to and from evonav's MLP ------------------------------------------------------------------

    @classmethod
    def from_params(
        cls,
        arch: MLPArchitecture,
        params: np.ndarray,
        *,
        provenance: Provenance | dict[str, Any] | None = None,
        description: str | None = None,
    ) -> Network:
        """Wrap an MLP (flat layout of `learners.algorithms.mlp`) as a network document."""
        W1, b1, w2, b2 = unpack(params, arch)
        if isinstance(provenance, dict):
            provenance = Provenance(**provenance)
        return cls(
            description=DESCRIPTION if description is None else description,
            architecture=Architecture(
                layers=[
                    LayerSpec(name="hidden", units=arch.hidden, activation="sigmoid"),
                    LayerSpec(name="output", units=1, activation="sigmoid"),
                ]
            ),
            input_scaling=InputScaling(distance_scale_m=arch.distance_scale_m),
            weights=[
                LayerWeights(layer="hidden", kernel=W1.tolist(), bias=b1.tolist()),
                LayerWeights(layer="output", kernel=w2[:, None].tolist(), bias=[b2]),
            ],
            provenance=provenance,
        )

    def to_mlp(self) -> tuple[MLPArchitecture, np.ndarray]:
        """(architecture, flat float64 parameters) in the layout of `learners.algorithms.mlp`."""
        hidden, output = self.weights
        arch = MLPArchitecture(
            hidden=self.architecture.layers[0].units,
            distance_scale_m=self.input_scaling.distance_scale_m,
        )
        params = pack(hidden.kernel, hidden.bias, np.asarray(output.kernel)[:, 0], output.bias[0])
        return arch, params

    def policy(self) -> MLPPolicy:
        """A policy that drives with this network."""
        return MLPPolicy(*self.to_mlp())


def _check_header(fmt: object, version: object) -> None:
    if fmt != FORMAT_NAME:
        raise NetworkFileError(f"not an evonav network file: format is {fmt!r}, expected {FORMAT_NAME!r}")
    if isinstance(version, bool) or not isinstance(version, int) or version not in SUPPORTED_VERSIONS:
        raise NetworkFileError(
            f"unsupported format_version {version!r}: this evonav reads versions "
            f"{', '.join(map(str, SUPPORTED_VERSIONS))}"
        )


def _check_matrix(what: str, rows: list[list[float]], shape: tuple[int, int]) -> None:
    lengths = {len(r) for r in rows}
    if len(lengths) > 1:
        raise ValueError(f"{what} is ragged: rows have lengths {sorted(lengths)}")
    got = (len(rows), lengths.pop() if lengths else 0)
    if got != shape:
        raise ValueError(f"{what} has shape {got}; the architecture needs {shape}")
    if not all(math.isfinite(v) for r in rows for v in r):
        raise ValueError(f"{what} contains non-finite values (NaN or infinity)")


def _describe(err: ValidationError) -> str:
    parts = []
    for e in err.errors():
        loc = ".".join(str(x) for x in e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        parts.append(f"{loc}: {msg}" if loc else msg)
    return "; ".join(parts)


def _from_document(doc: object, source: str) -> Network:
    """Validate a decoded document, turning every problem into a NetworkFileError."""
    if not isinstance(doc, dict):
        raise NetworkFileError(f"{source}: expected a JSON object, got {type(doc).__name__}")
    try:
        _check_header(doc.get("format"), doc.get("format_version"))
        return Network.model_validate(doc)
    except NetworkFileError as e:
        raise NetworkFileError(f"{source}: {e}") from None
    except ValidationError as e:
        raise NetworkFileError(f"{source}: invalid network: {_describe(e)}") from None


def _layer_names(doc: dict[str, Any]) -> list[object]:
    """Layer names as the (not yet validated) document states them; validation judges them later."""
    arch = doc.get("architecture")
    layers = arch.get("layers") if isinstance(arch, dict) else None
    if not isinstance(layers, list):
        return []
    return [layer.get("name") if isinstance(layer, dict) else None for layer in layers]


def _metadata_document(net: Network) -> dict[str, Any]:
    """The document without its weights (NPZ and ONNX carry the weights as arrays)."""
    return net.model_dump(mode="json", exclude={"weights"})


# --- JSON -----------------------------------------------------------------------------------------


def dumps_json(net: Network, *, indent: int | None = 2) -> str:
    # The standard json module writes repr(float), the shortest string that reads back to the same
    # float64, and reads it back exactly; allow_nan=False keeps the output valid JSON.
    return json.dumps(net.model_dump(mode="json"), indent=indent, allow_nan=False)


def loads_json(data: str | bytes, *, source: str = "JSON network") -> Network:
    if isinstance(data, bytes | bytearray):
        try:
            data = bytes(data).decode("utf-8")
        except UnicodeDecodeError as e:
            raise NetworkFileError(f"{source}: not UTF-8 text ({e})") from None
    try:
        doc = json.loads(data)
    except json.JSONDecodeError as e:
        raise NetworkFileError(f"{source}: not JSON ({e})") from None
    return _from_document(doc, source)


def save_json(net: Network, path: str | Path) -> None:
    Path(path).write_bytes(dumps(net, "json"))


def load_json(path: str | Path) -> Network:
    return loads_json(Path(path).read_bytes(), source=str(path))


# --- NPZ ------------------------------------------------------------------------------------------


def dumps_npz(net: Network) -> bytes:
    arrays = {"metadata": np.array(json.dumps(_metadata_document(net), allow_nan=False))}
    for i, w in enumerate(net.weights):
        arrays[f"layer{i}_kernel"] = np.array(w.kernel, dtype=np.float64)
        arrays[f"layer{i}_bias"] = np.array(w.bias, dtype=np.float64)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def loads_npz(data: bytes, *, source: str = "NPZ network") -> Network:
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as e:
        raise NetworkFileError(f"{source}: not a readable NPZ archive ({e})") from None
    meta = arrays.get("metadata")
    if meta is None or meta.shape != () or meta.dtype.kind != "U":
        raise NetworkFileError(f"{source}: no 'metadata' string array; not an evonav NPZ network")
    try:
        doc = json.loads(str(meta[()]))
    except json.JSONDecodeError as e:
        raise NetworkFileError(f"{source}: metadata is not JSON ({e})") from None
    if not isinstance(doc, dict):
        raise NetworkFileError(f"{source}: metadata is not a JSON object")
    weights = []
    for i, name in enumerate(_layer_names(doc)):
        kernel = _npz_array(arrays, f"layer{i}_kernel", 2, source)
        bias = _npz_array(arrays, f"layer{i}_bias", 1, source)
        weights.append({"layer": name, "kernel": kernel.tolist(), "bias": bias.tolist()})
    doc["weights"] = weights
    return _from_document(doc, source)


def _npz_array(arrays: dict[str, np.ndarray], key: str, ndim: int, source: str) -> np.ndarray:
    a = arrays.get(key)
    if a is None:
        raise NetworkFileError(f"{source}: missing array {key!r}")
    if a.dtype.kind != "f" or a.ndim != ndim:
        raise NetworkFileError(
            f"{source}: array {key!r} must be a {ndim}-D float array, got {a.dtype} with shape {a.shape}"
        )
    return a.astype(np.float64)


def save_npz(net: Network, path: str | Path) -> None:
    Path(path).write_bytes(dumps_npz(net))


def load_npz(path: str | Path) -> Network:
    return loads_npz(Path(path).read_bytes(), source=str(path))


# --- ONNX -----------------------------------------------------------------------------------------

ONNX_DOC = (
    "evonav path-quality network (Knudson & Tumer, section 2.3). Input 'state' float32 [N, 2]: the "
    "RAW per-path state, one row per candidate path: column 0 distance to the nearest object on "
    "the path in metres, column 1 path heading minus vehicle-relative destination bearing in "
    "degrees, in [-180, 180). The graph scales them itself: x0 = clip(distance / {scale} m, 0, 1), "
    "x1 = min(|heading_diff| / 180, 1). Output 'quality' float32 [N, 1]: path quality in [0, 1]; "
    "drive along the row of greatest quality. Output 'quality_logit' [N, 1]: the output "
    "pre-activation (same argmax, no saturation ties)."
)


def to_onnx(net: Network) -> bytes:
    """The network as an ONNX model (float32) that takes raw (distance_m, heading_diff_deg) rows."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    def const(name: str, value: Any) -> onnx.TensorProto:
        return numpy_helper.from_array(np.asarray(value, dtype=np.float32), name)

    scale = net.input_scaling.distance_scale_m
    inits = [
        const("input_divisor", [scale, net.input_scaling.heading_scale_deg]),
        const("heading_sign", [1.0, -1.0]),
        const("zero", 0.0),
        const("one", 1.0),
    ]
    # Scaling: divide, then max(x, x * [1, -1]) = [x0, |x1|], then clip to [0, 1]. Exactly the numpy
    # definition, for negative (invalid) distances too.
    nodes = [
        helper.make_node("Div", ["state", "input_divisor"], ["divided"], name="scale_inputs"),
        helper.make_node("Mul", ["divided", "heading_sign"], ["mirrored"], name="mirror_heading"),
        helper.make_node("Max", ["divided", "mirrored"], ["folded"], name="abs_heading"),
        helper.make_node("Clip", ["folded", "zero", "one"], ["x"], name="clip_inputs"),
    ]
    previous = "x"
    for i, (layer, w) in enumerate(zip(net.architecture.layers, net.weights, strict=True)):
        k, b = f"{layer.name}.kernel", f"{layer.name}.bias"
        inits += [const(k, w.kernel), const(b, w.bias)]
        last = i == len(net.weights) - 1
        pre = "quality_logit" if last else f"{layer.name}.preactivation"
        out = "quality" if last else layer.name
        nodes += [
            helper.make_node("MatMul", [previous, k], [f"{layer.name}.matmul"], name=f"{layer.name}_matmul"),
            helper.make_node("Add", [f"{layer.name}.matmul", b], [pre], name=f"{layer.name}_bias"),
            helper.make_node(_ONNX_ACTIVATIONS[layer.activation], [pre], [out], name=f"{layer.name}_act"),
        ]
        previous = out
    graph = helper.make_graph(
        nodes,
        "evonav_path_quality",
        [helper.make_tensor_value_info("state", TensorProto.FLOAT, ["N", 2])],
        [
            helper.make_tensor_value_info("quality", TensorProto.FLOAT, ["N", 1]),
            helper.make_tensor_value_info("quality_logit", TensorProto.FLOAT, ["N", 1]),
        ],
        initializer=inits,
    )
    model = helper.make_model(
        graph,
        opset_imports=[helper.make_opsetid("", ONNX_OPSET)],
        ir_version=ONNX_IR_VERSION,
        producer_name="evonav",
        producer_version=evonav_version(),
        doc_string=ONNX_DOC.format(scale=scale),
    )
    helper.set_model_props(
        model,
        {
            _META_PREFIX + "format": FORMAT_NAME,
            _META_PREFIX + "format_version": str(net.format_version),
            _META_PREFIX + "network": json.dumps(_metadata_document(net), allow_nan=False),
        },
    )
    onnx.checker.check_model(model)
    return model.SerializeToString()


def loads_onnx(data: bytes, *, source: str = "ONNX network") -> Network:
    """Read a model written by `to_onnx`: the document from metadata, weights from initializers."""
    import onnx
    from google.protobuf.message import DecodeError
    from onnx import numpy_helper

    try:
        model = onnx.load_model_from_string(bytes(data))
    except (DecodeError, ValueError, RuntimeError) as e:
        raise NetworkFileError(f"{source}: not an ONNX model ({e})") from None
    props = {p.key: p.value for p in model.metadata_props}
    if _META_PREFIX + "network" not in props:
        raise NetworkFileError(f"{source}: the ONNX model has no {_META_PREFIX}network metadata; not written by evonav")
    try:
        doc = json.loads(props[_META_PREFIX + "network"])
    except json.JSONDecodeError as e:
        raise NetworkFileError(f"{source}: {_META_PREFIX}network metadata is not JSON ({e})") from None
    if not isinstance(doc, dict):
        raise NetworkFileError(f"{source}: {_META_PREFIX}network metadata is not a JSON object")
    inits = {t.name: t for t in model.graph.initializer}
    weights = []
    for name in _layer_names(doc):
        entry: dict[str, Any] = {"layer": name}
        for part in ("kernel", "bias"):
            tensor = inits.get(f"{name}.{part}")
            if tensor is None:
                raise NetworkFileError(f"{source}: missing initializer {name}.{part!s}")
            entry[part] = numpy_helper.to_array(tensor).astype(np.float64).tolist()
        weights.append(entry)
    doc["weights"] = weights
    return _from_document(doc, source)


def save_onnx(net: Network, path: str | Path) -> None:
    Path(path).write_bytes(to_onnx(net))


def load_onnx(path: str | Path) -> Network:
    return loads_onnx(Path(path).read_bytes(), source=str(path))


# --- any format -----------------------------------------------------------------------------------


def dumps(net: Network, fmt: str) -> bytes:
    """The network encoded as `fmt` ('json', 'npz' or 'onnx'), for downloads."""
    if fmt == "json":
        return (dumps_json(net) + "\n").encode("utf-8")
    if fmt == "npz":
        return dumps_npz(net)
    if fmt == "onnx":
        return to_onnx(net)
    raise NetworkFileError(f"unknown network format {fmt!r} (known: {', '.join(FORMATS)})")


def sniff_format(data: bytes) -> str:
    """Guess the encoding of uploaded bytes: NPZ is a zip, JSON starts with '{', else ONNX."""
    if data[:4] == b"PK\x03\x04":
        return "npz"
    if data.lstrip()[:1] == b"{":
        return "json"
    return "onnx"


def loads(data: bytes, fmt: str | None = None, *, source: str = "network") -> Network:
    """Decode bytes in `fmt`, or in the sniffed format when fmt is None (uploads)."""
    fmt = sniff_format(data) if fmt is None else fmt
    if fmt == "json":
        return loads_json(data, source=source)
    if fmt == "npz":
        return loads_npz(data, source=source)
    if fmt == "onnx":
        return loads_onnx(data, source=source)
    raise NetworkFileError(f"unknown network format {fmt!r} (known: {', '.join(FORMATS)})")


def _format_of(path: Path) -> str:
    fmt = path.suffix.lower().removeprefix(".")
    if fmt not in FORMATS:
        raise NetworkFileError(f"{path}: unknown network file type {path.suffix!r} (use .json, .npz or .onnx)")
    return fmt


def save(net: Network, path: str | Path) -> None:
    """Write in the format given by the suffix (.json, .npz, .onnx)."""
    path = Path(path)
    path.write_bytes(dumps(net, _format_of(path)))


def load(path: str | Path) -> Network:
    """Read a network file, dispatching on its suffix (.json, .npz, .onnx)."""
    path = Path(path)
    return loads(path.read_bytes(), _format_of(path), source=str(path))
