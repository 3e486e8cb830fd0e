"""Shared fixtures: every model of the registry is tested by the generic FMI tests, plus
the small test models under tests/models/."""

from __future__ import annotations

from pathlib import Path

import pytest

import spintether_fmu
from spintether_fmu.build import build_fmu

TESTS = Path(__file__).resolve().parent
TEST_MODELS = TESTS / "models"


def pytest_report_header(config):
    return f"models: {', '.join(spintether_fmu.models())}"


@pytest.fixture(scope="session")
def test_fmu_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("test_fmus")


@pytest.fixture(scope="session")
def build_test_model(test_fmu_dir):
    """Build a model of tests/models/ (once per session)."""
    built: dict[str, Path] = {}

    def build(folder: str) -> Path:
        if folder not in built:
            built[folder] = build_fmu(TEST_MODELS / folder, test_fmu_dir,
                                      src_root=spintether_fmu.source_root())
        return built[folder]

    return build
