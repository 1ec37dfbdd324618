import sys
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


@pytest.fixture(scope="session")
def synthesis():
    """(settings, results) of one full synthesis from the shipped inputs (~15 s)."""
    from tools.synth import pipeline

    warnings.filterwarnings("ignore", category=FutureWarning)
    return pipeline.run()


@pytest.fixture(scope="session")
def by_name(synthesis):
    return {r.design.name: r for r in synthesis[1]}
