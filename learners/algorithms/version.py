"""The installed evonav's version: stamped into network files (provenance, the ONNX producer) and shown by the API.

It is the distribution's own (pyproject.toml), read from its metadata, so a wheel, an editable install and a
container all say which evonav made a file. Running from a source tree that was never installed says "unknown".
"""

from __future__ import annotations

from importlib import metadata


def evonav_version() -> str:
    try:
        return metadata.version("evonav")
    except metadata.PackageNotFoundError:
        return "unknown"
