"""Shared paths for the package's tests (run from any directory)."""

import pathlib

import pytest

#: The repository root (mbd-py/tests/ is two levels below it).
ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture
def root() -> pathlib.Path:
    return ROOT


def example_model(name: str) -> pathlib.Path:
    """A model of examples/models."""
    return ROOT / "examples" / "models" / name


def test_model(name: str) -> pathlib.Path:
    """A model of mbd-model/tests (models/, malformed/)."""
    return ROOT / "mbd-model" / "tests" / name


test_model.__test__ = False  # not a test, despite its name
