"""Shared test fixtures: where the repository and ../shared live."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

#: CI runs every property test on a fixed sequence of examples, so a red run can be rerun and
#: a green one means the same examples passed; local runs keep drawing new examples (and
#: save what fails in .hypothesis/), which is how new regressions are found and then pinned
#: with @example.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
CORPUS = SHARED / "corpus" / "pat"
EXAMPLES = REPO / "examples"


@pytest.fixture(scope="session")
def corpus_dir() -> Path:
    if not CORPUS.is_dir():
        pytest.fail(f"the PAT corpus is missing: expected it at {CORPUS}")
    return CORPUS
