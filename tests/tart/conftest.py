"""The ``tart demo`` the tests of tests/tart read: made once for the whole test run."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.shared_build import build_once

DEMO_ARGS = ["--participants", "2", "--trials", "1", "--no-progress", "--workers", "1"]
"""The demo's arguments besides ``--out`` (the robot trials in the test's process: their
worker processes are tests/robot/test_same_seed.py's)."""


def three_touch_similarity(patch: pytest.MonkeyPatch) -> None:
    """The demo's step 2 (the fabrics' similarity) from 3 touches of each fabric, not 12."""
    from robot.survey import difficulty

    measure = difficulty.measure_difficulty
    patch.setattr(difficulty, "measure_difficulty",
                  lambda sensor, fabrics, **kw: measure(sensor, fabrics, **{**kw, "touches": 3}))


def make_demo(folder: Path) -> None:
    """``tart demo`` into ``folder/demo`` from an empty touch cache (``folder/cache``), as on a
    user's first run; step 2's similarity from 3 touches of each fabric, not 12 (its 96
    renders were most of the time; the measure itself is
    tests/robot/test_catalogue_difficulty.py's)."""
    import contextlib

    from tart.cli import main

    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("TART_CACHE_DIR", str(folder / "cache"))
        three_touch_similarity(patch)
        folder.mkdir(parents=True)
        with open(folder / "stdout.txt", "w", encoding="utf-8") as printed, \
                contextlib.redirect_stdout(printed):
            code = main(["demo", "--out", str(folder / "demo"), *DEMO_ARGS])
        assert code == 0, (folder / "stdout.txt").read_text(encoding="utf-8")


@pytest.fixture(scope="session")
def demo(tmp_path_factory) -> Path:
    """The demo's folder (``data/``, ``report/``; what it printed is ``../stdout.txt``):
    read it, never write into it."""
    pytest.importorskip("taxim")
    return build_once(tmp_path_factory, "tart-demo", make_demo) / "demo"
