"""The JavaScript tools of ``js/`` (``make js``), for the tests that drive them; those tests skip, saying why, without Node.js."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

JS = Path(__file__).resolve().parents[1] / "js"
MODULES = JS / "node_modules"


def node() -> str:
    """The ``node`` executable, or skip the test: these tools run on Node.js."""
    found = shutil.which("node")
    if found is None:
        reason = "Node.js is not installed (`node` is not on PATH): install Node.js 20 or newer, then `make js`"
        print(reason)
        pytest.skip(reason)
    return found


def package_file(relative: str) -> Path:
    """A file of an installed package under ``js/node_modules``; with Node.js present, missing packages are an error."""
    node()
    path = MODULES / relative
    if not path.exists():
        pytest.fail(f"{path} is missing: run `make js` (npm ci in js/) to install the pinned JavaScript tools")
    return path
