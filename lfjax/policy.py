"""A trained policy as one small file (params + what is needed to act), and `load_policy`.

    policy = lfjax.load_policy("runs/full/seed0")   # a run's seed directory or the .msgpack file
    actions = policy.act(obs)                       # [B, 36·frame_stack] → [B] greedy indices (jit-able)
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
from flax import serialization

from lfjax.env.actions import action_table
from lfjax.env.config import EnvConfig
from lfjax.learners.networks import QNetwork

POLICY_FILE = "policy.msgpack"
FORMAT_VERSION = 1


@dataclasses.dataclass(frozen=True)
class Policy:
    """Greedy policy of a trained Q-network."""

    params: Any
    network: QNetwork
    frame_stack: int
    env_config: EnvConfig

    @property
    def actions(self) -> jax.Array:
        """The [40, 2] (v, ω) table the policy's indices refer to."""
        return action_table(self.env_config.action_table)

    @property
    def action_table(self) -> str:
        return self.env_config.action_table

    def q_values(self, obs: jax.Array) -> jax.Array:
        return self.network.apply(self.params, obs)  # [B, 40]

    def act(self, obs: jax.Array) -> jax.Array:
        """[B, 36·frame_stack] → [B] int32 greedy action indices."""
        return jnp.argmax(self.q_values(obs), axis=-1).astype(jnp.int32)


def _network_meta(net: QNetwork) -> dict:
    return {k: getattr(net, k) for k in ("num_actions", "hidden", "num_layers", "head_hidden", "dueling", "layer_norm")}


def save_policy(path: str | Path, params: Any, network: QNetwork, frame_stack: int, env_config: EnvConfig,
                extra: dict | None = None) -> Path:
    """Write params + metadata to one msgpack file (a few MB)."""
    from lfjax.config import to_dict

    meta = {"format": FORMAT_VERSION, "network": _network_meta(network), "frame_stack": frame_stack,
            "env": to_dict(env_config), **(extra or {})}
    blob = serialization.msgpack_serialize({"params": serialization.to_state_dict(jax.device_get(params)),
                                            "meta": json.dumps(meta)})
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_bytes(blob)
    tmp.replace(path)
    return path


def load_policy(path: str | Path) -> Policy:
    """Load a policy from a run's `seed<k>/` directory or from its `policy.msgpack` file."""
    from lfjax.config import _from_dict

    path = Path(path)
    if path.is_dir():
        path = path / POLICY_FILE
    if not path.is_file():
        raise ValueError(f"no policy file at {str(path)!r}")
    try:
        blob = serialization.msgpack_restore(path.read_bytes())
        meta = json.loads(blob["meta"])
    except Exception as err:  # noqa: BLE001 - any decoding failure means the same thing to the user
        raise ValueError(f"policy file {str(path)!r} is corrupt or not a policy: {err}") from None
    network = QNetwork(**meta["network"])
    params = jax.tree_util.tree_map(jnp.asarray, blob["params"])
    return Policy(params=params, network=network, frame_stack=int(meta["frame_stack"]),
                  env_config=_from_dict(EnvConfig, meta["env"], "env"))
