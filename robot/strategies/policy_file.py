"""Reading a stable-baselines3 policy file (``.zip``) without unpickling anything.

stable-baselines3's own ``PPO.load`` runs ``cloudpickle.loads`` on every ``:serialized:``
field of the zip's ``data`` entry (``stable_baselines3/common/save_util.py``,
``json_to_data``), so a policy file someone sends a lab runs whatever it carries. This
module reads the zip itself:

- ``data`` as JSON, keeping plain values only: the spaces (``observation_space.spaces``,
  ``action_space.n``), the network (``policy_kwargs``' ``net_arch``, ``activation_fn``...)
  and, for DQN, ``exploration_rate``. A pickled field is never unpickled: its opcodes are
  read (:func:`robot.core.pickle_scan.pickle_calls`), which names the policy class, and a
  field that would import or call anything a file saved by stable-baselines3 does not is
  refused in one line (:data:`PICKLE_IMPORTS`, :func:`allowed_call`);
- ``policy.pth`` with ``torch.load(weights_only=True)`` (tensors only);
- every member's size from the zip's directory, before anything is read (a zip bomb stops
  there; :data:`MAX_MEMBER_BYTES`).

The policy is rebuilt from stable-baselines3's own policy class of that name, on the
declared spaces and architecture, and the weights are loaded into it strictly (every
parameter present, every shape equal), so it acts as ``PPO.load`` of the same file would
(``tests/robot/test_policy_file.py`` compares the actions).

Examples
--------
>>> parse_spaces("{'platform': Discrete(5), 'posterior': Box(0.0, 1.0, (13,), float32)}")
{'platform': ('Discrete', 5, 0), 'posterior': ('Box', 0.0, 1.0, (13,), 'float32')}
>>> allowed_call("cloudpickle.cloudpickle.subimport('numpy')")
True
>>> allowed_call("cloudpickle.cloudpickle.subimport('os')"), allowed_call("builtins.exec")
(False, False)
"""

from __future__ import annotations

import base64
import binascii
import io
import json
import math
import re
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from protocols.errors import TartError
from robot.core.pickle_scan import first_unsafe, pickle_calls, weights_only_refusal

__all__ = ["MAX_MEMBER_BYTES", "PICKLE_IMPORTS", "LoadedPolicy", "allowed_call", "parse_spaces",
           "read_policy_file"]

MAX_MEMBER_BYTES = {"data": 4 * 2**20, "policy.pth": 64 * 2**20}
"""Largest ``data`` and ``policy.pth`` read (uncompressed, as the zip's directory declares
them): a policy on the environment's observations is a few hundred kB."""

_MAX_MEMBERS = 64

_POLICY_CLASSES = {
    "PPO": {"stable_baselines3.common.policies.ActorCriticPolicy",
            "stable_baselines3.common.policies.ActorCriticCnnPolicy",
            "stable_baselines3.common.policies.MultiInputActorCriticPolicy"},
    "DQN": {"stable_baselines3.dqn.policies.DQNPolicy",
            "stable_baselines3.dqn.policies.CnnPolicy",
            "stable_baselines3.dqn.policies.MultiInputPolicy"},
}
_POLICY_CLASSES["A2C"] = _POLICY_CLASSES["PPO"]

_SB3_NAMES = {
    "stable_baselines3.common.utils": ("ConstantSchedule", "FloatSchedule", "LinearSchedule",
                                       "constant_fn", "get_schedule_fn", "get_linear_fn"),
    "stable_baselines3.common.buffers": ("RolloutBuffer", "DictRolloutBuffer", "ReplayBuffer",
                                         "DictReplayBuffer"),
    "stable_baselines3.common.type_aliases": ("TrainFreq", "TrainFrequencyUnit"),
    "stable_baselines3.common.torch_layers": ("FlattenExtractor", "CombinedExtractor",
                                              "NatureCNN"),
    "gymnasium.spaces.box": ("Box",), "gymnasium.spaces.discrete": ("Discrete",),
    "gymnasium.spaces.dict": ("Dict",), "gymnasium.spaces.multi_discrete": ("MultiDiscrete",),
    "gymnasium.spaces.multi_binary": ("MultiBinary",), "gymnasium.spaces.tuple": ("Tuple",),
    "torch.nn.modules.activation": ("Tanh", "ReLU", "ELU", "LeakyReLU", "GELU", "SiLU",
                                    "Sigmoid", "Softplus", "Mish", "Hardtanh"),
    "torch.optim.adam": ("Adam",), "torch.optim.adamw": ("AdamW",),
    "torch.optim.rmsprop": ("RMSprop",), "torch.optim.sgd": ("SGD",),
    "collections": ("OrderedDict", "deque"), "copyreg": ("_reconstructor",),
    "builtins": ("object", "float", "int", "bool", "complex", "slice", "getattr"),
    "types": ("CodeType",),
    "numpy": ("dtype", "ndarray", "float32", "float64", "int64", "bool_"),
    "numpy.random._pickle": ("__bit_generator_ctor", "__generator_ctor",
                             "__randomstate_ctor"),
    "numpy.random._pcg64": ("PCG64",), "numpy.random._mt19937": ("MT19937",),
    "numpy.random.bit_generator": ("SeedSequence", "__pyx_unpickle_SeedSequence"),
}
for _numpy_core in ("numpy._core", "numpy.core"):  # numpy 2 and numpy 1 spell them so
    _SB3_NAMES[f"{_numpy_core}.multiarray"] = ("scalar", "_reconstruct")
    _SB3_NAMES[f"{_numpy_core}.numeric"] = ("_frombuffer",)
for _cloudpickle in ("cloudpickle.cloudpickle", "cloudpickle.cloudpickle_fast"):
    # a schedule saved as a plain function: built from its bytecode, never called on load
    # (_make_skel_func and _fill_function: cloudpickle 1.x, which stable-baselines3 1.x used)
    _SB3_NAMES[_cloudpickle] = ("_builtin_type", "_make_function", "_function_setstate",
                                "_make_cell", "_make_empty_cell", "subimport",
                                "_make_skel_func", "_fill_function")

PICKLE_IMPORTS = frozenset(
    {f"{module}.{name}" for module, names in _SB3_NAMES.items() for name in names}
    | set().union(*_POLICY_CLASSES.values()))
"""Every global a pickled field may name: what stable-baselines3 1.x-2.x writes for its
policy classes, spaces, buffers, schedules, activations and optimizers."""

_SUBIMPORTS = ("math", "numpy", "torch", "stable_baselines3", "gymnasium")
_UNCALLED = {"builtins.getattr"}  # followed as a lookup by the scan: allowed for names only


def allowed_call(name: str) -> bool:
    """Whether a call a pickled field makes on load is one stable-baselines3 files make.

    Constructors of the allowed classes, cloudpickle's building of a function from its
    bytecode, and ``subimport`` of numpy, math, torch, gymnasium or stable-baselines3
    (a saved function's globals); nothing else (:data:`PICKLE_IMPORTS`).
    """
    base = name.split("(", 1)[0].removesuffix(".__setstate__")
    if base.endswith(".subimport"):
        match = re.fullmatch(r"[\w.]+\.subimport\('([\w.]+)'\)", name)
        return bool(match) and match.group(1).split(".")[0] in _SUBIMPORTS
    if base in _UNCALLED:
        return True
    return base in PICKLE_IMPORTS or base == "types.CodeType"


_SPACE = re.compile(
    r"'(?P<key>\w+)': (?:Discrete\((?P<n>\d+)(?:, start=(?P<start>-?\d+))?\)"
    r"|Box\((?P<low>-?(?:inf|[\d.e+-]+)), (?P<high>-?(?:inf|[\d.e+-]+)), "
    r"\((?P<shape>[\d, ]*)\), (?P<dtype>\w+)\))")


def parse_spaces(text: str) -> dict[str, tuple[Any, ...]]:
    """A Dict space's sub-spaces from the text stable-baselines3 writes beside its pickle.

    Parameters
    ----------
    text : str
        ``observation_space.spaces``: ``{'key': Discrete(n), 'key': Box(low, high, shape,
        dtype)}`` (scalar bounds; the only sub-spaces the environment has).

    Returns
    -------
    dict
        key -> ``("Discrete", n, start)`` or ``("Box", low, high, shape, dtype)``.

    Raises
    ------
    ValueError
        When the text holds anything else.
    """
    body = text.strip()
    if not (body.startswith("{") and body.endswith("}")):
        raise ValueError(f"not a mapping of spaces: {text[:80]!r}")
    body = body[1:-1].strip()
    found: dict[str, tuple[Any, ...]] = {}
    position = 0
    while position < len(body):
        match = _SPACE.match(body, position)
        if not match:
            raise ValueError(f"a space it cannot rebuild: {body[position:position + 60]!r}")
        if match["n"] is not None:
            found[match["key"]] = ("Discrete", int(match["n"]), int(match["start"] or 0))
        else:
            shape = tuple(int(s) for s in match["shape"].replace(" ", "").split(",") if s)
            found[match["key"]] = ("Box", float(match["low"]), float(match["high"]), shape,
                                   match["dtype"])
        position = match.end()
        if body.startswith(", ", position):
            position += 2
        elif position < len(body):
            raise ValueError(f"unexpected text in the spaces: {body[position:position + 60]!r}")
    return found


def _space(entry: tuple[Any, ...]) -> Any:
    from gymnasium import spaces

    if entry[0] == "Discrete":
        return spaces.Discrete(entry[1], start=entry[2])
    _, low, high, shape, dtype = entry
    return spaces.Box(low, high, shape, dtype=np.dtype(dtype))


@dataclass
class LoadedPolicy:
    """A stable-baselines3 policy rebuilt from a file's plain parts.

    Attributes
    ----------
    policy : stable_baselines3.common.policies.BasePolicy
        The network, weights loaded, in evaluation mode.
    algorithm : str
        ``PPO``, ``A2C`` or ``DQN``.
    exploration_rate : float
        DQN's epsilon when it samples (``predict(..., deterministic=False)``); 0 otherwise.
    """

    policy: Any
    algorithm: str
    exploration_rate: float = 0.0

    @property
    def observation_space(self) -> Any:
        """The observation space it was trained on."""
        return self.policy.observation_space

    @property
    def action_space(self) -> Any:
        """Its action space (``Discrete``)."""
        return self.policy.action_space

    def predict(self, observation: Any, deterministic: bool = True,
                rng: np.random.Generator | None = None) -> tuple[np.ndarray, None]:
        """The action for ``observation``, as the algorithm's own ``predict`` gives it.

        Parameters
        ----------
        observation : dict or numpy.ndarray
            One observation of :attr:`observation_space`.
        deterministic : bool
            The most likely action; ``False`` samples it (torch's generator) or, for DQN,
            takes a uniform action with probability ``exploration_rate`` drawn from ``rng``.
        rng : numpy.random.Generator, optional
            DQN's exploration draws (stable-baselines3 uses numpy's global generator).

        Returns
        -------
        (numpy.ndarray, None)
        """
        if not deterministic and self.exploration_rate > 0:
            rng = rng if rng is not None else np.random.default_rng()
            if rng.random() < self.exploration_rate:
                return np.array(int(rng.integers(self.action_space.n))), None
        action, _ = self.policy.predict(observation, deterministic=deterministic)
        return action, None


def _refuse(path: str | Path, message: str) -> TartError:
    return TartError(f"{path}: {message}")


def _member(archive: zipfile.ZipFile, name: str, path: str | Path) -> bytes:
    info = archive.getinfo(name)
    limit = MAX_MEMBER_BYTES[name]
    if info.file_size > limit:
        raise _refuse(path, f"its {name} is {info.file_size} bytes uncompressed, over the "
                            f"{limit} a policy file may hold (a zip bomb?)")
    with archive.open(info) as handle:  # zipfile reads no more than the declared size
        return handle.read(limit + 1)


def _plain_data(raw: bytes, path: str | Path) -> dict[str, Any]:
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise _refuse(path, f"its data entry is not JSON ({type(exc).__name__})") from None
    if not isinstance(data, dict):
        raise _refuse(path, "its data entry is not a JSON object")
    return data


def _check_pickles(data: dict[str, Any], path: str | Path) -> dict[str, tuple[str, ...]]:
    """Each pickled field's imports; refuse the file when one would run anything else."""
    imports: dict[str, tuple[str, ...]] = {}
    for key, value in data.items():
        if not (isinstance(value, dict) and ":serialized:" in value):
            continue
        try:
            raw = base64.b64decode(str(value[":serialized:"]), validate=True)
            found = pickle_calls(raw)
        except (binascii.Error, ValueError) as exc:
            raise _refuse(path, f"data field {key!r} is no readable pickle ({exc})") from None
        unsafe = first_unsafe(found, allow_import=PICKLE_IMPORTS.__contains__,
                              allow_call=allowed_call)
        if unsafe:
            raise _refuse(path, f"data field {key!r} would run code when unpickled ({unsafe}); "
                                "TART never unpickles a policy file and refuses one that "
                                "carries code")
        imports[key] = found.imports
    return imports


def _plain(value: Any) -> Any:
    """A field's plain value: itself, or the first-level plain items beside its pickle."""
    if isinstance(value, dict) and ":serialized:" in value:
        return {k: v for k, v in value.items() if not k.startswith(":")}
    return value


_CLASS_TEXT = re.compile(r"<class '([\w.]+)'>")
_ACTIVATIONS = {f"torch.nn.modules.activation.{name}" for name in
                _SB3_NAMES["torch.nn.modules.activation"]}
_EXTRACTORS = {f"stable_baselines3.common.torch_layers.{name}" for name in
               _SB3_NAMES["stable_baselines3.common.torch_layers"]}
_IGNORED_KWARGS = {"optimizer_class", "optimizer_kwargs", "ortho_init", "log_std_init",
                   "use_expln", "full_std", "squash_output", "use_sde"}
"""Settings of training or of continuous actions: nothing a discrete policy's actions use."""


def _named_class(text: Any, allowed: set[str], what: str, path: str | Path) -> Any:
    import importlib

    match = _CLASS_TEXT.fullmatch(str(text))
    if not match or match.group(1) not in allowed:
        raise _refuse(path, f"policy_kwargs {what} {str(text)[:80]!r} is not one TART rebuilds "
                            f"({', '.join(sorted(n.rsplit('.', 1)[1] for n in allowed))})")
    module, name = match.group(1).rsplit(".", 1)
    return getattr(importlib.import_module(module), name)


def _plain_setting(key: str, value: Any) -> bool:
    if key in {"share_features_extractor", "normalize_images"}:
        return isinstance(value, bool)
    return key == "features_extractor_kwargs" and isinstance(value, dict) and all(
        isinstance(v, (int, float, bool)) for v in value.values())


def _policy_kwargs(data: dict[str, Any], path: str | Path) -> dict[str, Any]:
    declared = _plain(data.get("policy_kwargs") or {})
    if not isinstance(declared, dict):
        raise _refuse(path, "its policy_kwargs is not a mapping")
    kwargs: dict[str, Any] = {}
    for key, value in declared.items():
        if key in _IGNORED_KWARGS or key == "device":
            continue
        if key == "net_arch":
            if isinstance(value, list) and len(value) == 1 and isinstance(value[0], dict):
                value = value[0]  # stable-baselines3 < 1.8 wrote [dict(pi=..., vf=...)]
            layers = list(value.values()) if isinstance(value, dict) else [value]
            if not all(isinstance(v, list) and all(isinstance(n, int) and n > 0 for n in v)
                       for v in layers) or (isinstance(value, dict)
                                            and not set(value) <= {"pi", "vf", "qf"}):
                raise _refuse(path, f"policy_kwargs net_arch {value!r} is not lists of layer "
                                    "sizes")
            kwargs[key] = value
        elif key == "activation_fn":
            kwargs[key] = _named_class(value, _ACTIVATIONS, "activation_fn", path)
        elif key == "features_extractor_class":
            kwargs[key] = _named_class(value, _EXTRACTORS, "features_extractor_class", path)
        elif _plain_setting(key, value):
            kwargs[key] = value
        else:
            raise _refuse(path, f"policy_kwargs {key}={str(value)[:60]!r} is not a setting TART "
                                "rebuilds a policy with")
    return kwargs


def _spaces(data: dict[str, Any], path: str | Path) -> tuple[Any, Any]:
    from gymnasium import spaces

    observation = _plain(data.get("observation_space"))
    action = _plain(data.get("action_space"))
    if not isinstance(observation, dict) or not isinstance(action, dict):
        raise _refuse(path, "it declares no observation or action space")
    try:
        if "spaces" in observation:
            entries = parse_spaces(str(observation["spaces"]))
            observation_space = spaces.Dict({k: _space(v) for k, v in entries.items()})
        else:
            low, high = observation.get("low_repr"), observation.get("high_repr")
            observation_space = _space(("Box", float(low), float(high),
                                        tuple(observation["_shape"]), str(observation["dtype"])))
        if int(action.get("start", 0)) != 0:
            raise ValueError("an action space that does not start at 0")
        action_space = spaces.Discrete(int(action["n"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise _refuse(path, f"its spaces cannot be rebuilt from their plain description "
                            f"({exc}); TART reads Dict, Box and Discrete spaces") from None
    return observation_space, action_space


def _weights(archive: zipfile.ZipFile, path: str | Path) -> dict[str, Any]:
    import pickle

    import torch

    raw = _member(archive, "policy.pth", path)
    try:
        state = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except (pickle.UnpicklingError, RuntimeError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise _refuse(path, f"its policy.pth is not plain weights "
                            f"({weights_only_refusal(exc)[:300]})") from None
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise _refuse(path, "its policy.pth is not a state dict of tensors")
    for name, tensor in state.items():
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            raise _refuse(path, f"its weight {name!r} holds non-finite values")
    return state


def read_policy_file(path: str | Path, algorithm: str = "PPO") -> LoadedPolicy:
    """The policy in a stable-baselines3 ``.zip``, rebuilt without unpickling.

    Parameters
    ----------
    path : str or Path
        A file ``PPO.save`` / ``A2C.save`` / ``DQN.save`` wrote.
    algorithm : str
        The class that wrote it.

    Returns
    -------
    LoadedPolicy

    Raises
    ------
    TartError
        One line naming the file: not a zip, a member too large, a pickled field that
        would run code, a policy class of another algorithm, weights that are not plain
        tensors or do not fit the declared network.
    """
    from stable_baselines3.common.policies import BasePolicy

    if algorithm not in _POLICY_CLASSES:
        raise TartError(f"strategy 'policy': algorithm {algorithm!r} is not one of "
                        f"{', '.join(_POLICY_CLASSES)}")
    try:
        archive = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError) as exc:
        raise _refuse(path, f"not a stable-baselines3 policy file ({exc})") from None
    with archive:
        names = archive.namelist()
        if len(names) > _MAX_MEMBERS:
            raise _refuse(path, f"the zip holds {len(names)} members, not a policy file")
        missing = [name for name in ("data", "policy.pth") if name not in names]
        if missing:
            raise _refuse(path, f"not a stable-baselines3 policy file (no {' or '.join(missing)} "
                                "in the zip)")
        data = _plain_data(_member(archive, "data", path), path)
        imports = _check_pickles(data, path)
        declared = [n for n in imports.get("policy_class", ()) if n in PICKLE_IMPORTS]
        classes = [n for n in declared if n.startswith("stable_baselines3") and "policies" in n]
        if len(classes) != 1 or classes[0] not in _POLICY_CLASSES[algorithm]:
            raise _refuse(path, f"its policy class ({', '.join(classes) or 'none'}) is not a "
                                f"{algorithm} policy")
        observation_space, action_space = _spaces(data, path)
        kwargs = _policy_kwargs(data, path)
        state = _weights(archive, path)
    import importlib

    module, name = classes[0].rsplit(".", 1)
    cls = getattr(importlib.import_module(module), name)
    try:
        policy = cls(observation_space, action_space, lambda _: 0.0, **kwargs)
        policy.load_state_dict(state, strict=True)
    except (RuntimeError, ValueError, TypeError, KeyError, AssertionError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise _refuse(path, f"its weights do not fit the network it declares ({first[:200]})"
                      ) from None
    if not isinstance(policy, BasePolicy):  # pragma: no cover - the classes above all are
        raise _refuse(path, "not a stable-baselines3 policy")
    policy.set_training_mode(False)
    rate = data.get("exploration_rate", 0.0) if algorithm == "DQN" else 0.0
    if not isinstance(rate, (int, float)) or not 0.0 <= rate <= 1.0 or math.isnan(rate):
        raise _refuse(path, f"its exploration_rate {rate!r} is not a probability")
    return LoadedPolicy(policy, algorithm, float(rate))
