import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


# property-based and fuzz tests draw from a fixed seed, so a run can be repeated exactly
from hypothesis import settings  # noqa: E402

settings.register_profile("ebcage", derandomize=True, print_blob=True)
settings.load_profile("ebcage")
