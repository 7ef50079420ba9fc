"""Fixtures of the surrogate tests: an analytic stand-in damper and small surrogates trained on it."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest
from ersfd.surrogate import TrainSpec, train

_spec = importlib.util.spec_from_file_location("surrogate_standin", Path(__file__).with_name("standin.py"))
standin = importlib.util.module_from_spec(_spec)
sys.modules["surrogate_standin"] = standin
_spec.loader.exec_module(standin)

#: Reduced training size for CI (the shipped files use the TrainSpec defaults).
SMALL = TrainSpec(n_eps=10, n_b=6, n_phi=24, n_val_pos=20, n_val_dir=8)


@pytest.fixture(scope="session")
def standin_pi():
    return standin.Standin(film="pi")


@pytest.fixture(scope="session")
def standin_2pi():
    return standin.Standin(film="2pi")


@pytest.fixture(scope="session")
def sur_pi(standin_pi):
    return train(full=standin_pi, spec=SMALL)


@pytest.fixture(scope="session")
def sur_2pi(standin_2pi):
    return train(full=standin_2pi, spec=SMALL)
