"""Shared fixtures of the Python package's tests (run: `pytest tests/python` after `pip install .`)."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def root():
    return ROOT


@pytest.fixture
def enap_cli():
    """The `enap` binary (ENAP_BIN, else debug/ or release/ of CARGO_TARGET_DIR or target/, else the PATH); the
    tests comparing with it fail in CI when it is missing and skip elsewhere."""
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    candidates = [os.environ.get("ENAP_BIN"), target / "debug/enap", target / "release/enap", shutil.which("enap")]
    for c in candidates:
        if c and Path(c).is_file():
            return lambda *args: subprocess.run([str(c), *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    if os.environ.get("CI"):
        pytest.fail("the enap binary is missing: run `cargo build` first (or set ENAP_BIN)")
    pytest.skip("the enap binary is not built")


class DictMealy:
    """A Mealy machine as a Python SUL (AALpy's protocol), from enap JSON's transition list."""

    def __init__(self, model_json):
        self.initial = model_json["initial"]
        self.delta = {(t["from"], t["input"]): (t["output"], t["to"]) for t in model_json["transitions"]}
        self.state = self.initial
        self.steps = 0
        self.resets = 0

    def pre(self):
        self.state = self.initial
        self.resets += 1

    def post(self):
        pass

    def step(self, letter):
        self.steps += 1
        out, self.state = self.delta[(self.state, letter)]
        return out
