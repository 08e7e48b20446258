"""Shared fixtures: the default set-up and its reference (designed once per session)."""
import pytest

from entryguide.model import Config, Setup
from entryguide.reference import build_reference


@pytest.fixture(scope="session")
def setup():
    return Setup()


@pytest.fixture(scope="session")
def reference(setup):
    return build_reference(setup)


@pytest.fixture(scope="session")
def config():
    return Config()
