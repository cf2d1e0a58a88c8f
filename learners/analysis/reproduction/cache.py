"""Numbers the reproduction computes from stored networks without learning (table 1, figure 9, the sensitivity
tables), kept in a JSON file with the key they were computed for and recomputed only when the key changes."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any


def cached(path: Path, key: Any, compute: Callable[[], Any]) -> Any:
    """`compute()`'s value, from `path` when it holds one computed for `key` (the same networks, runs and seed)."""
    try:
        saved = json.loads(path.read_text())
        if saved.get("key") == key:
            return saved["value"]
    except (FileNotFoundError, json.JSONDecodeError):
        pass
    value = compute()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"key": key, "value": value}))
    return value
