"""Every JSON document the package writes goes through here, so none carries a NaN or an
infinity: Python's json writes them as bare NaN/Infinity, which is not JSON (the app's
JSON.parse and most readers reject the file), and a result that is NaN is a bug to name, not a
number to publish. The refusal names the file and the key path,
`public/models/manifest.json: models[2].metrics.mse is NaN`.

    write_json(path, doc, indent=1)                   # path.write_text(json.dumps(doc, indent=1) + "\\n")
    text = json_text(doc, str(path), indent=1)        # for writers that write elsewhere and rename
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .errors import NonFiniteError


def non_finite_word(value: float) -> str:
    """NaN, Infinity or -Infinity: how JSON's readers and JavaScript spell them."""
    return "NaN" if np.isnan(value) else "Infinity" if value > 0 else "-Infinity"


def _non_finite_path(doc: Any, path: str = "") -> tuple[str, float] | None:
    """The key path and value of the first NaN or infinity in `doc`, depth first, or None."""
    if isinstance(doc, float):
        return None if math.isfinite(doc) else (path, doc)
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, (list, tuple)) else ()
    for key, value in items:
        found = _non_finite_path(
            value, f"{path}[{key}]" if isinstance(key, int) else f"{path}.{key}" if path else str(key)
        )
        if found is not None:
            return found
    return None


def json_text(doc: Any, where: str, **options: Any) -> str:
    """json.dumps(doc, **options) refusing NaN and infinity with a NonFiniteError that names
    `where` (the file) and the key path."""
    try:
        return json.dumps(doc, allow_nan=False, **options)
    except ValueError:
        found = _non_finite_path(doc)
        if found is None:
            raise  # not a non-finite number (a circular reference): json's own message
        path, value = found
        raise NonFiniteError(f"{where}: {path or 'the document'} is {non_finite_word(value)}") from None


def write_json(path: Path, doc: Any, end: str = "\n", **options: Any) -> None:
    """`doc` as JSON into `path` (json.dumps `options`, then `end`), refusing NaN and infinity."""
    path.write_text(json_text(doc, str(path), **options) + end)
