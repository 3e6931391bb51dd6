import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SAMPLES = ROOT / "samples_3dm"
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE / "stability"))


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", help="run the long studies marked slow")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow"):
        return
    skip = pytest.mark.skip(reason="long study: run with --runslow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def samples():
    return SAMPLES
