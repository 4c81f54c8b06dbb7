import importlib.util
from pathlib import Path

import numpy as np
import pytest

from fluidbed import Case


@pytest.fixture
def small_case():
    """A small 3-D periodic box without gravity, for particle-level tests."""
    def make(**overrides):
        data = {
            "name": "test",
            "domain": {"dimension": 3, "length": [0.004, 0.004, 0.004], "cells": [8, 8, 8]},
            "particles": {"initial": {"kind": "lattice", "height": 0.001}},
            "physics": {"gravity": 0.0},
            "gas": {"enabled": False},
            "time": {"end_time": 0.0},
        }
        for key, value in overrides.items():
            section, name = key.rsplit("__", 1) if "__" in key else ("", key)
            table = data
            for part in [p for p in section.split("__") if p]:
                table = table.setdefault(part, {})
            table[name] = value
        return Case.from_dict(data)
    return make


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def validation_script():
    """Loads a script of validation/ (not part of the package) as a module: load("compare")."""
    def load(name):
        path = Path(__file__).resolve().parents[1] / "validation" / f"{name}.py"
        spec = importlib.util.spec_from_file_location(f"validation_{name}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    return load
