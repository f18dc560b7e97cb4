"""A stable-baselines3 policy file is read without unpickling: a real one acts as ``PPO.load``
of it does, and one whose pickled fields carry a payload is refused in one line, exit 2,
before the payload could run (a marker file it would write stays absent), with nothing
written under ``--out``.

The hostile files are made here from a real ``PPO.save``; each payload is shown to be live
(stable-baselines3's own loader, or ``cloudpickle.loads``, runs it and writes the marker)
after TART has refused it.
"""

from __future__ import annotations

import base64
import contextlib
import json
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="the rl extra (pip install -e '.[rl]') is not "
                                                "installed")
import cloudpickle
import gymnasium as gym
from gymnasium import spaces

from protocols import TartError
from robot.core.pickle_scan import pickle_calls
from robot.strategies.policy_file import read_policy_file
from tart.cli import main


class PosteriorEnv(gym.Env):
    """The spaces of ``tart/FabricMatch-v0`` with ``observation="posterior"`` (budget 15)."""

    observation_space = spaces.Dict({
        "posterior": spaces.Box(0.0, 1.0, (13,), dtype=np.float32),
        "platform": spaces.Discrete(5), "touches": spaces.Discrete(16)})
    action_space = spaces.Discrete(5)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, True, False, {}


def observations(n: int = 300) -> list[dict]:
    rng = np.random.default_rng(7)
    return [{"posterior": rng.random(13, dtype=np.float32), "platform": int(rng.integers(5)),
             "touches": int(rng.integers(16))} for _ in range(n)]


def saved(tmp_path: Path, algorithm: str, name: str = "benign.zip", **kwargs) -> Path:
    import stable_baselines3

    cls = getattr(stable_baselines3, algorithm)
    extra = {"n_steps": 16, "batch_size": 8} if algorithm == "PPO" else {}
    if algorithm == "DQN":
        extra = {"buffer_size": 64, "learning_starts": 0}
    model = cls("MultiInputPolicy", PosteriorEnv(), seed=3, device="cpu", **extra, **kwargs)
    if algorithm != "DQN":  # weights moved off their initial values, so ties are unlikely
        model.learn(32)
    path = tmp_path / name
    model.save(path)
    return path


def outputs(policy, obs: list[dict]) -> np.ndarray:
    import torch

    batch = {key: np.stack([np.asarray(o[key]) for o in obs]) for key in obs[0]}
    tensor, _ = policy.obs_to_tensor(batch)
    with torch.no_grad():
        if hasattr(policy, "q_net"):
            return policy.q_net(tensor).numpy()
        return policy.get_distribution(tensor).distribution.probs.numpy()


CASES = {
    "ppo-default": ("PPO", {}),
    "ppo-relu-pi-vf": ("PPO", {"policy_kwargs": {"net_arch": {"pi": [16, 8], "vf": [4]},
                                                 "activation_fn": __import__("torch").nn.ReLU}}),
    "ppo-unshared": ("PPO", {"policy_kwargs": {"net_arch": [8],
                                               "share_features_extractor": False}}),
    "a2c-default": ("A2C", {}),
    "dqn-default": ("DQN", {"policy_kwargs": {"net_arch": [32, 16]}}),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_real_policy_acts_as_stable_baselines3s_own_load_of_it(tmp_path, case):
    import stable_baselines3

    algorithm, kwargs = CASES[case]
    path = saved(tmp_path, algorithm, **kwargs)
    theirs = getattr(stable_baselines3, algorithm).load(path, device="cpu")
    ours = read_policy_file(path, algorithm)
    obs = observations()
    expected = [int(theirs.predict(o, deterministic=True)[0]) for o in obs]
    assert [int(ours.predict(o, deterministic=True)[0]) for o in obs] == expected
    # and the numbers behind the actions: action probabilities, or DQN's Q-values
    np.testing.assert_allclose(outputs(ours.policy, obs), outputs(theirs.policy, obs),
                               rtol=1e-6, atol=1e-7)
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space


def test_sampled_actions_follow_the_same_torch_seed(tmp_path):
    import stable_baselines3
    import torch

    path = saved(tmp_path, "PPO")
    theirs = stable_baselines3.PPO.load(path, device="cpu")
    ours = read_policy_file(path, "PPO")
    obs = observations(100)
    torch.manual_seed(11)
    expected = [int(theirs.predict(o, deterministic=False)[0]) for o in obs]
    torch.manual_seed(11)
    assert [int(ours.predict(o, deterministic=False)[0]) for o in obs] == expected


# --- hostile files --------------------------------------------------------------------


def with_field(benign: Path, out: Path, key: str, payload: bytes) -> Path:
    """``benign`` with data field ``key`` replaced by the pickle ``payload`` (the layout
    stable-baselines3's ``data_to_json`` writes)."""
    with zipfile.ZipFile(benign) as src:
        data = json.loads(src.read("data"))
        data[key] = {":type:": "<class 'function'>",
                     ":serialized:": base64.b64encode(payload).decode()}
        with zipfile.ZipFile(out, "w") as dst:
            for info in src.infolist():
                dst.writestr(info, json.dumps(data, indent=4) if info.filename == "data"
                             else src.read(info))
    return out


def with_member(benign: Path, out: Path, name: str, content: bytes,
                compression: int = zipfile.ZIP_STORED) -> Path:
    with zipfile.ZipFile(benign) as src, zipfile.ZipFile(out, "w") as dst:
        for info in src.infolist():
            if info.filename != name:
                dst.writestr(info, src.read(info))
        dst.writestr(zipfile.ZipInfo(name), content, compress_type=compression)
    return out


class WritesMarker:
    """Unpickled, it writes its marker file (``exec`` by name in the pickle)."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (exec, (f"open({str(self.marker)!r}, 'w').write('the payload ran')",))


def made_function_called(marker: Path) -> bytes:
    """cloudpickle of an object whose reduction calls a function pickled by value."""
    where = str(marker)

    def boom():
        with open(where, "w", encoding="utf-8") as handle:
            handle.write("the payload ran")

    class Calls:
        def __reduce__(self):
            return (boom, ())

    return cloudpickle.dumps(Calls())


def torch_payload(marker: Path) -> bytes:
    import io

    import torch

    buffer = io.BytesIO()
    torch.save({"action_net.weight": WritesMarker(marker)}, buffer)
    return buffer.getvalue()


def hostile(case: str, benign: Path, tmp_path: Path, marker: Path) -> Path:
    out = tmp_path / f"{case}.zip"
    if case == "lr_schedule-exec":
        return with_field(benign, out, "lr_schedule", pickle.dumps(WritesMarker(marker)))
    if case == "observation_space-built-function-called":
        return with_field(benign, out, "observation_space", made_function_called(marker))
    if case == "clip_range-os-system":
        return with_field(benign, out, "clip_range",
                          f"cos\nsystem\n(S'touch {marker}'\ntR.".encode())
    if case == "policy.pth-pickle":
        return with_member(benign, out, "policy.pth", torch_payload(marker))
    raise AssertionError(case)


HOSTILE = {
    "lr_schedule-exec": r"data field 'lr_schedule' would run code when unpickled \(import of "
                        r"builtins\.exec\)",
    "observation_space-built-function-called": r"data field 'observation_space' would run "
                                               r"code when unpickled \(REDUCE of an object "
                                               r"the pickle built\)",
    "clip_range-os-system": r"data field 'clip_range' would run code when unpickled \(import "
                            r"of os\.system\)",
    "policy.pth-pickle": r"its policy\.pth is not plain weights \(it holds more than tensors "
                         r"\(Unsupported global: GLOBAL exec was not an allowed global by "
                         r"default\); nothing in it was run\)",
}


def run_refused(capsys, path: Path, out: Path) -> str:
    status = main(["robot", "run", "robot-default", "--set",
                   f"strategies=[{{name: policy, path: {path}}}]", "--out", str(out)])
    captured = capsys.readouterr()
    assert status == 2
    assert "Traceback" not in captured.err
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


@pytest.mark.parametrize("case", sorted(HOSTILE))
def test_a_policy_file_carrying_a_payload_is_refused_before_it_runs(tmp_path, capsys, case):
    import re

    import stable_baselines3

    marker = tmp_path / "payload-ran"
    path = hostile(case, saved(tmp_path, "PPO"), tmp_path, marker)
    line = run_refused(capsys, path, tmp_path / "out")
    assert re.search(HOSTILE[case], line), line
    assert line.startswith(f"tart: error: {path}: ")
    assert not marker.exists()
    assert not (tmp_path / "out").exists()
    # the file is live: a loader that unpickles runs it
    if case == "policy.pth-pickle":  # torch.load without weights_only unpickles it
        import io

        import torch

        with zipfile.ZipFile(path) as archive:
            torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=False)
    else:
        # the payload runs before the loader fails on what it returned
        with contextlib.suppress(Exception):
            stable_baselines3.PPO.load(path, device="cpu")
    assert marker.exists()


def test_a_zip_bomb_in_the_data_entry_is_refused_from_the_directory(tmp_path, capsys):
    path = with_member(saved(tmp_path, "PPO"), tmp_path / "bomb.zip", "data",
                       b" " * (48 * 2**20), zipfile.ZIP_DEFLATED)
    assert path.stat().st_size < 2**20  # 48 MiB of data in well under 1 MiB of file
    line = run_refused(capsys, path, tmp_path / "out")
    assert "its data is 50331648 bytes uncompressed, over the 4194304 a policy file may " \
           "hold" in line
    assert not (tmp_path / "out").exists()


def test_weights_that_do_not_fit_the_declared_network_are_refused(tmp_path):
    import io

    import torch

    benign = saved(tmp_path, "PPO")
    with zipfile.ZipFile(benign) as archive:
        state = torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)
    state["action_net.weight"] = torch.zeros(3, 64)  # three actions, not five
    buffer = io.BytesIO()
    torch.save(state, buffer)
    path = with_member(benign, tmp_path / "shape.zip", "policy.pth", buffer.getvalue())
    with pytest.raises(TartError, match=r"its weights do not fit the network it declares"):
        read_policy_file(path, "PPO")


def test_a_file_of_another_algorithm_is_refused(tmp_path):
    with pytest.raises(TartError, match=r"its policy class \(stable_baselines3\.dqn\.policies\."
                                        r"MultiInputPolicy\) is not a PPO policy"):
        read_policy_file(saved(tmp_path, "DQN"), "PPO")


def test_the_scan_names_what_a_pickle_would_import_and_call_without_running_it(tmp_path):
    marker = tmp_path / "payload-ran"
    found = pickle_calls(pickle.dumps(WritesMarker(marker)))
    assert found.imports == ("builtins.exec",)
    assert found.calls == (f"builtins.exec(\"open({str(marker)!r}, 'w').write('the payload "
                           f"ran')\")",)
    found = pickle_calls(made_function_called(marker))
    assert "REDUCE of an object the pickle built" in found.unnamed
    assert not marker.exists()


@pytest.mark.parametrize("protocol", range(pickle.HIGHEST_PROTOCOL + 1))
def test_the_scan_follows_every_pickle_protocol(tmp_path, protocol):
    """GLOBAL (0-3) and STACK_GLOBAL (4-5), memoised callables and nested containers: the
    payload is named whichever way the pickle spells it; plain data makes no unnamed call."""
    import collections

    marker = tmp_path / "payload-ran"
    found = pickle_calls(pickle.dumps([WritesMarker(marker), {"again": WritesMarker(marker)}],
                                      protocol=protocol))
    assert [c.split("(", 1)[0] for c in found.calls] == ["builtins.exec", "builtins.exec"]
    plain = pickle_calls(pickle.dumps({"a": collections.OrderedDict(x=1), "b": (1.5, b"z"),
                                       "c": np.arange(3)}, protocol=protocol))
    assert "collections.OrderedDict" in plain.imports
    assert not plain.unnamed
    assert not marker.exists()
