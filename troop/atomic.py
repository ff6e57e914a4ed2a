"""Writing result files so that a reader never sees half a file.

A leaf (standard library only): the app and the pipelines both write through it.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any


def write_atomically(path: Path, write: Callable[[Path], Any]) -> None:
    """`write` a temporary file beside `path`, then move it into place in one step."""
    partial = path.with_name(path.name + ".part")
    write(partial)
    os.replace(partial, path)


def write_json(path: Path, data: dict[str, Any]) -> None:
    write_atomically(path, lambda p: p.write_text(json.dumps(data, indent=2)))
