import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="module")
def cup():
    """The library's demo scene, loaded once per test module that asks for it."""
    from ebcage.library import scenes
    return scenes.load("cup")


# property-based and fuzz tests draw from a fixed seed, so a run can be repeated exactly
from hypothesis import settings  # noqa: E402

settings.register_profile("ebcage", derandomize=True, print_blob=True)
settings.load_profile("ebcage")


def pytest_collection_modifyitems(config, items):
    """Under xdist, the tests marked slow first, dealt evenly: each worker's first share of the
    collection (the scheduler hands out contiguous shares and steals from their ends) starts with
    its part of the slow tests and ends with quick ones, so no long test starts last and the run
    does not end on one worker alone.  The order of tests never matters otherwise."""
    workers = int(getattr(config, "workerinput", {}).get("workercount", 0))
    if workers < 2:
        return
    slow = [it for it in items if it.get_closest_marker("slow")]
    quick = [it for it in items if not it.get_closest_marker("slow")]
    ordered = []
    for w in range(workers):  # worker w's share, dealt as the scheduler deals the collection
        share = (len(items) - len(ordered)) // (workers - w)
        mine = slow[w::workers]
        take = max(0, share - len(mine))
        ordered += mine + quick[:take]
        del quick[:take]
    items[:] = ordered + quick
