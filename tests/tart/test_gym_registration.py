"""``import tart`` registers the task's Gymnasium ids cheaply, as a new user expects:
``python -c "import gymnasium, tart; gymnasium.make('tart/FabricMatch-v0')"`` works, and
torch and ap_gym load only when an environment is made. Each check runs in a fresh
interpreter (this one has imported everything already)."""

from __future__ import annotations

import subprocess
import sys

import pytest


def run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)


def test_import_tart_registers_both_ids_and_make_then_works():
    pytest.importorskip("gymnasium", reason="the rl extra is not installed")
    done = run("import sys, gymnasium, tart\n"
               "print(sorted(i for i in gymnasium.registry if i.startswith('tart/')))\n"
               "print('torch' in sys.modules, 'ap_gym' in sys.modules)\n"
               "env = gymnasium.make('tart/FabricMatch-v0')\n"
               "print(type(env.unwrapped).__name__, 'torch' in sys.modules)")
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == [
        "['tart/ActiveFabricMatch-v0', 'tart/FabricMatch-v0']",
        "False False",  # registering imported neither
        "FabricMatchEnv True"]


def test_import_tart_works_without_gymnasium():
    """The session window's PsychoPy environment has no rl extra."""
    done = run("import sys; sys.modules['gymnasium'] = None\n"
               "import tart; print(tart.__version__ is not None)")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "True"
