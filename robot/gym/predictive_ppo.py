"""An agent that explores and predicts: PPO with a prediction head, for ap_gym environments.

The recipe of the ap_gym authors' baselines (Schneider et al., APPLE, whose PPO variant
is ``dense/ppo=ppo``): one network with three heads on a shared encoder — an actor for
the inner action, a critic, and a predictor — trained together. The actor and critic
learn by PPO (clipped surrogate, GAE) on the environment's reward, which in ap_gym is
the base reward minus the loss of the prediction the agent made; the predictor learns
by that same loss, differentiated (the environment's ``loss_fn.torch``) against the
target ap_gym reports after each step (``info["prediction"]["target"]``), weighted by
``p_coef``. APPLE defaults kept: γ 0.99, λ 0.95, clip 0.2, entropy 0.01, value 0.5,
prediction 1.0, Adam 3e-4, gradient norm 0.5, tanh.

What is smaller than APPLE: an MLP over a flat observation instead of a transformer over
the episode's history. On ``tart/ActiveFabricMatch-v0`` with ``observation="posterior"``
the observation already summarises the history (the learner's match posterior, its
MC-dropout spread, the touch counts), so no memory is needed; image observations would
need an image encoder, and are refused. The inner action must be ``Discrete``.

Vector environments step with Gymnasium's ``NEXT_STEP`` autoreset (ap_gym's): the step
after an episode's end is a reset, whose transition belongs to no episode and is
dropped from the update.

Examples
--------
>>> agent = PredictivePPO(seed=0).fit(vector_env, total_steps=20_000)  # doctest: +SKIP
>>> action = agent.act(observation)   # {"action": ..., "prediction": logits}  # doctest: +SKIP
>>> agent.save("agent.pt"); PredictivePPO.load("agent.pt")  # doctest: +SKIP
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from torch import nn

from protocols.errors import TartError

__all__ = ["FlatObservation", "PredictivePPO"]


class FlatObservation:
    """A ``Dict``/``Box``/``Discrete`` observation space as one float vector: boxes
    flattened, discretes one-hot, ``Dict`` keys in the space's order.

    Parameters
    ----------
    space : gymnasium.spaces.Space
        The single environment's observation space.
    """

    def __init__(self, space: spaces.Space) -> None:
        items = space.spaces.items() if isinstance(space, spaces.Dict) else [(None, space)]
        self.fields: list[tuple[str | None, str, int, int]] = []  # key, kind, size, start
        for key, sub in items:
            if isinstance(sub, spaces.Discrete):
                self.fields.append((key, "discrete", int(sub.n), int(sub.start)))
            elif isinstance(sub, spaces.Box) and len(sub.shape) <= 1 \
                    and np.issubdtype(sub.dtype, np.floating):
                self.fields.append((key, "box", int(np.prod(sub.shape)), 0))
            else:
                raise TartError(f"PredictivePPO takes flat observations; {key or 'the space'} "
                                f"is {sub} (an image needs an encoder: use "
                                "observation='posterior' or 'features')")
        self.size = sum(size for _, _, size, _ in self.fields)

    def __call__(self, observation: Any, batch: int | None = None) -> np.ndarray:
        """``[batch, size]`` float32 (``batch=None``: one observation, ``[1, size]``)."""
        parts = []
        for key, kind, size, start in self.fields:
            value = np.asarray(observation[key] if key is not None else observation)
            rows = 1 if batch is None else batch
            if kind == "discrete":
                hot = np.zeros((rows, size), dtype=np.float32)
                hot[np.arange(rows), value.reshape(rows).astype(np.int64) - start] = 1.0
                parts.append(hot)
            else:
                parts.append(value.reshape(rows, size).astype(np.float32))
        return np.concatenate(parts, axis=1)


class _Network(nn.Module):
    def __init__(self, inputs: int, actions: int, classes: int, hidden: int) -> None:
        super().__init__()
        self.encoder = nn.Sequential(nn.Linear(inputs, hidden), nn.Tanh(),
                                     nn.Linear(hidden, hidden), nn.Tanh())
        self.actor = nn.Linear(hidden, actions)
        self.critic = nn.Linear(hidden, 1)
        self.predictor = nn.Linear(hidden, classes)
        nn.init.orthogonal_(self.actor.weight, 0.01)
        nn.init.zeros_(self.actor.bias)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        h = self.encoder(x)
        return self.actor(h), self.critic(h).squeeze(-1), self.predictor(h)


class PredictivePPO:
    """PPO on the inner action with a predictor trained by the environment's loss.

    Parameters
    ----------
    hidden : int
        Width of the encoder's two layers.
    n_steps : int
        Steps per copy of the vector env between updates.
    batch_size : int
        Minibatch size of an update.
    n_epochs : int
        Passes over a rollout per update.
    learning_rate, gamma, gae_lambda, clip, ent_coef, vf_coef, p_coef, max_grad_norm : float
        PPO's (APPLE's defaults); ``p_coef`` weighs the prediction loss.
    seed : int
        Seeds the network, the action sampling and the minibatches.
    """

    def __init__(self, *, hidden: int = 64, n_steps: int = 64, batch_size: int = 64,
                 n_epochs: int = 10, learning_rate: float = 3e-4, gamma: float = 0.99,
                 gae_lambda: float = 0.95, clip: float = 0.2, ent_coef: float = 0.01,
                 vf_coef: float = 0.5, p_coef: float = 1.0, max_grad_norm: float = 0.5,
                 seed: int = 0) -> None:
        self.params = {"hidden": hidden, "n_steps": n_steps, "batch_size": batch_size,
                       "n_epochs": n_epochs, "learning_rate": learning_rate, "gamma": gamma,
                       "gae_lambda": gae_lambda, "clip": clip, "ent_coef": ent_coef,
                       "vf_coef": vf_coef, "p_coef": p_coef, "max_grad_norm": max_grad_norm,
                       "seed": seed}
        self.seed = int(seed)
        self.net: _Network | None = None
        self.flat: FlatObservation | None = None
        self.observation_space: spaces.Space | None = None
        self.history: list[dict[str, float]] = []
        self.num_timesteps = 0

    # ---------------------------------------------------------------- building

    def _build(self, observation_space: spaces.Space, actions: int, classes: int) -> None:
        torch.manual_seed(self.seed)
        self.observation_space = observation_space
        self.flat = FlatObservation(observation_space)
        self.net = _Network(self.flat.size, actions, classes, int(self.params["hidden"]))

    @staticmethod
    def _sizes(env: Any) -> tuple[spaces.Space, int, int]:
        inner = env.single_inner_action_space
        if not isinstance(inner, spaces.Discrete):
            raise TartError(f"PredictivePPO needs a Discrete inner action, got {inner}")
        prediction = env.single_prediction_space
        return env.single_observation_space, int(inner.n), int(np.prod(prediction.shape))

    # ---------------------------------------------------------------- training

    def fit(self, env: Any, total_steps: int, *, seconds: float | None = None,
            callback: Callable[[dict[str, float]], None] | None = None) -> PredictivePPO:
        """Train on an ap_gym vector env for ``total_steps`` steps (over all copies) or
        ``seconds`` of wall time, whichever comes first.

        Parameters
        ----------
        env : ap_gym vector env
            E.g. ``ap_gym.make_vec("tart/ActiveFabricMatch-v0", num_envs=2, ...)``; its
            ``loss_fn.torch`` scores the predictor.
        total_steps : int
            Environment steps (one per copy per vector step), reset steps included.
        seconds : float, optional
            Stop after the first update past this much wall time.
        callback : callable, optional
            Called after every update with its figures (``self.history``'s row).

        Returns
        -------
        PredictivePPO
            Itself, trained.
        """
        observation_space, actions, classes = self._sizes(env)
        if self.net is None:
            self._build(observation_space, actions, classes)
        assert self.net is not None and self.flat is not None
        loss_fn = env.loss_fn
        p = self.params
        n, steps = env.num_envs, int(p["n_steps"])
        optimiser = torch.optim.Adam(self.net.parameters(), lr=float(p["learning_rate"]),
                                     eps=1e-5)
        generator = torch.Generator().manual_seed(self.seed)
        obs, _ = env.reset(seed=self.seed)
        x = self.flat(obs, n)
        ended = np.zeros(n, dtype=np.bool_)
        started = time.perf_counter()
        while self.num_timesteps < total_steps:
            rollout = self._collect(env, x, ended, steps, generator)
            x, ended = rollout.pop("next_x"), rollout.pop("next_ended")
            self.num_timesteps += n * steps
            row = self._update(rollout, loss_fn, optimiser, generator)
            row.update(timesteps=self.num_timesteps,
                       seconds=round(time.perf_counter() - started, 1))
            self.history.append(row)
            if callback is not None:
                callback(row)
            if seconds is not None and time.perf_counter() - started >= seconds:
                break
        return self

    def _collect(self, env: Any, x: np.ndarray, ended: np.ndarray, steps: int,
                 generator: torch.Generator) -> dict[str, Any]:
        assert self.net is not None and self.flat is not None
        n = env.num_envs
        xs, acts, logps, values, rewards, terms, dones, valid, targets = ([] for _ in range(9))
        finals: list[float] = []
        correct: list[float] = []
        for _ in range(steps):
            with torch.no_grad():
                logits, value, prediction = self.net(torch.from_numpy(x))
                dist = torch.distributions.Categorical(logits=logits)
                action = _sample(dist, generator)
            obs, reward, terminated, truncated, info = env.step(
                {"action": action.numpy(), "prediction": prediction.numpy().astype(np.float64)})
            # a vector env of single envs has no target on a step where every copy resets
            target = np.asarray(info.get("prediction", {}).get("target", np.zeros(n)),
                                dtype=np.int64)
            xs.append(x)
            acts.append(action.numpy())
            logps.append(dist.log_prob(action).numpy())
            values.append(value.numpy())
            rewards.append(np.asarray(reward, dtype=np.float32))
            terms.append(np.asarray(terminated, dtype=np.bool_))
            done = np.asarray(terminated, dtype=np.bool_) | np.asarray(truncated, dtype=np.bool_)
            dones.append(done)
            valid.append(~ended)
            targets.append(target)
            for i in np.flatnonzero(done & ~ended):
                finals.append(float(reward[i]))
                correct.append(float(np.argmax(prediction[i].numpy()) == target[i]))
            ended = done
            x = self.flat(obs, n)
        with torch.no_grad():
            _, last_value, _ = self.net(torch.from_numpy(x))
        return {"x": np.stack(xs), "action": np.stack(acts), "logp": np.stack(logps),
                "value": np.stack(values), "next_value": last_value.numpy(),
                "reward": np.stack(rewards), "terminated": np.stack(terms),
                "done": np.stack(dones), "valid": np.stack(valid), "target": np.stack(targets),
                "final_reward": finals, "final_correct": correct,
                "next_x": x, "next_ended": ended}

    def _advantages(self, r: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        """GAE over the rollout; a reset step (``valid`` false) belongs to no episode."""
        gamma, lam = float(self.params["gamma"]), float(self.params["gae_lambda"])
        steps = len(r["reward"])
        values = np.concatenate([r["value"], r["next_value"][None]], axis=0)
        advantages = np.zeros_like(r["reward"])
        running = np.zeros(r["reward"].shape[1], dtype=np.float32)
        for t in reversed(range(steps)):
            keeps = 1.0 - r["terminated"][t]  # value of what follows: 0 past a true end
            goes_on = 1.0 - r["done"][t]      # the same episode continues into step t + 1
            delta = r["reward"][t] + gamma * values[t + 1] * keeps - values[t]
            running = delta + gamma * lam * goes_on * running
            running = np.where(r["valid"][t], running, 0.0)
            advantages[t] = running
        return advantages, advantages + r["value"]

    def _update(self, r: dict[str, Any], loss_fn: Any, optimiser: torch.optim.Optimizer,
                generator: torch.Generator) -> dict[str, float]:
        assert self.net is not None
        p = self.params
        advantages, returns = self._advantages(r)
        keep = r["valid"].reshape(-1)
        x = torch.from_numpy(r["x"].reshape(-1, r["x"].shape[-1])[keep])
        action = torch.from_numpy(r["action"].reshape(-1)[keep])
        old_logp = torch.from_numpy(r["logp"].reshape(-1)[keep])
        adv = torch.from_numpy(advantages.reshape(-1)[keep])
        ret = torch.from_numpy(returns.reshape(-1)[keep])
        target = torch.from_numpy(r["target"].reshape(-1)[keep])
        figures: dict[str, list[float]] = {"policy_loss": [], "value_loss": [],
                                           "prediction_loss": [], "entropy": []}
        count, batch = len(x), int(p["batch_size"])
        for _ in range(int(p["n_epochs"])):
            order = torch.randperm(count, generator=generator)
            for start in range(0, count, batch):
                idx = order[start:start + batch]
                logits, value, prediction = self.net(x[idx])
                dist = torch.distributions.Categorical(logits=logits)
                logp = dist.log_prob(action[idx])
                a = adv[idx]
                if len(a) > 1:
                    a = (a - a.mean()) / (a.std() + 1e-8)
                ratio = torch.exp(logp - old_logp[idx])
                clip = float(p["clip"])
                policy_loss = -torch.min(ratio * a, torch.clamp(ratio, 1 - clip, 1 + clip) * a
                                         ).mean()
                value_loss = ((value - ret[idx]) ** 2).mean()
                prediction_loss = loss_fn.torch(prediction, target[idx], (len(idx),)).mean()
                entropy = dist.entropy().mean()
                loss = (policy_loss + float(p["vf_coef"]) * value_loss
                        + float(p["p_coef"]) * prediction_loss - float(p["ent_coef"]) * entropy)
                optimiser.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(self.net.parameters(), float(p["max_grad_norm"]))
                optimiser.step()
                for name, value_ in (("policy_loss", policy_loss), ("value_loss", value_loss),
                                     ("prediction_loss", prediction_loss),
                                     ("entropy", entropy)):
                    figures[name].append(float(value_.detach()))
        row = {name: round(float(np.mean(v)), 4) for name, v in figures.items()}
        finals, correct = r["final_reward"], r["final_correct"]
        row.update(episodes=len(finals),
                   final_accuracy=round(float(np.mean(correct)), 4) if correct else float("nan"),
                   mean_reward=round(float(r["reward"][r["valid"]].mean()), 4))
        return row

    # ---------------------------------------------------------------- acting

    def act(self, observation: Any, *, batch: int | None = None,
            deterministic: bool = True) -> dict[str, np.ndarray]:
        """The action for one observation (``batch=None``) or a batch of ``batch``.

        Returns
        -------
        dict
            ``{"action": int or [batch], "prediction": [4] or [batch, 4] logits}``.
        """
        if self.net is None or self.flat is None:
            raise RuntimeError("the agent is not trained (call fit() or load())")
        with torch.no_grad():
            logits, _, prediction = self.net(torch.from_numpy(self.flat(observation, batch)))
            if deterministic:
                action = logits.argmax(dim=-1)
            else:
                action = torch.distributions.Categorical(logits=logits).sample()
        actions, predictions = action.numpy(), prediction.numpy().astype(np.float64)
        if batch is None:
            return {"action": int(actions[0]), "prediction": predictions[0]}
        return {"action": actions, "prediction": predictions}

    # ---------------------------------------------------------------- files

    def save(self, path: str | Path) -> None:
        """Write the agent (its settings, observation layout and weights) to ``path``."""
        if self.net is None or self.flat is None:
            raise RuntimeError("the agent is not trained (call fit() or load())")
        torch.save({"params": self.params, "fields": self.flat.fields,
                    "actions": self.net.actor.out_features,
                    "classes": self.net.predictor.out_features,
                    "num_timesteps": self.num_timesteps,
                    "state_dict": self.net.state_dict()}, Path(path))

    @classmethod
    def load(cls, path: str | Path) -> PredictivePPO:
        """An agent :meth:`save` wrote."""
        path = Path(path)
        if not path.is_file():
            raise TartError(f"{path}: no such agent file")
        data = torch.load(path, map_location="cpu", weights_only=True)
        agent = cls(**data["params"])
        flat = FlatObservation.__new__(FlatObservation)
        flat.fields = [tuple(f) for f in data["fields"]]
        flat.size = sum(f[2] for f in flat.fields)
        agent.flat = flat
        agent.net = _Network(flat.size, int(data["actions"]), int(data["classes"]),
                             int(data["params"]["hidden"]))
        agent.net.load_state_dict(data["state_dict"])
        agent.num_timesteps = int(data["num_timesteps"])
        return agent


def _sample(dist: torch.distributions.Categorical, generator: torch.Generator) -> torch.Tensor:
    """A draw from ``dist`` with ``generator`` (Categorical.sample takes none)."""
    return torch.multinomial(dist.probs, 1, generator=generator).squeeze(-1)
