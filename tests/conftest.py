"""pytest configuration shared by the test files: which tests share a pytest-xdist worker.

``make test`` runs pytest on two workers (``-n 2 --dist loadgroup``). Tests are spread over
the workers one by one, except the groups below, whose tests must run on one worker to stay
cheap:

* the code blocks of one Markdown file (``tests/test_docs.py::test_block_runs``): each block
  runs after the earlier blocks of its file, in their working folder, so a block sent to the
  other worker would run all of its predecessors again;
* the tests of a module with an expensive module-scoped fixture (an end-to-end run whose
  outputs several tests inspect), which each worker would otherwise build once.

Without xdist (a plain ``pytest``) the marks have no effect.
"""

from __future__ import annotations

import pytest

#: Test modules whose module-scoped fixture is an end-to-end run worth building only once.
SHARED_FIXTURE_MODULES = frozenset(
    {"test_fox_experiment.py", "test_lqr_experiment.py", "test_figures.py"}
)


def pytest_configure(config: pytest.Config) -> None:
    # Registered here too, so that the mark is known (filterwarnings = error) without xdist.
    config.addinivalue_line(
        "markers", "xdist_group(name): run every test of the group on one pytest-xdist worker"
    )


def xdist_group_of(item: pytest.Item) -> str | None:
    """The worker group of a test, or None for a test that may run on any worker."""
    callspec = getattr(item, "callspec", None)
    if getattr(item, "originalname", None) == "test_block_runs" and callspec is not None:
        block = callspec.params.get("block")
        if block is not None:
            return f"docs:{block.path.name}"
    if item.path.name in SHARED_FIXTURE_MODULES:
        return item.path.name
    return None


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        group = xdist_group_of(item)
        if group is not None and item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(group))
