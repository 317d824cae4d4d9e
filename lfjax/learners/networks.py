"""Q-networks: a shared torso of FC(256) + LayerNorm + ReLU layers, and a dueling (eq. 3) or plain head."""

from __future__ import annotations

import flax.linen as nn
import jax
import jax.numpy as jnp


class QNetwork(nn.Module):
    """obs [B, D] → Q [B, num_actions]."""

    num_actions: int = 40
    hidden: int = 256
    num_layers: int = 3
    head_hidden: int = 128
    dueling: bool = True
    layer_norm: bool = True

    @nn.compact
    def __call__(self, obs: jax.Array) -> jax.Array:
        x = obs
        for _ in range(self.num_layers):
            x = nn.Dense(self.hidden)(x)
            if self.layer_norm:
                x = nn.LayerNorm()(x)
            x = nn.relu(x)
        if not self.dueling:
            return nn.Dense(self.num_actions)(nn.relu(nn.Dense(self.head_hidden)(x)))  # [B, A]
        value = nn.Dense(1)(nn.relu(nn.Dense(self.head_hidden)(x)))  # [B, 1]
        adv = nn.Dense(self.num_actions)(nn.relu(nn.Dense(self.head_hidden)(x)))  # [B, A]
        return value + adv - jnp.mean(adv, axis=-1, keepdims=True)  # eq. 3


def network_from_config(agent, num_actions: int) -> QNetwork:
    """The `QNetwork` an `AgentConfig` describes (both learners build their network here)."""
    return QNetwork(num_actions=num_actions, hidden=agent.hidden, num_layers=agent.num_layers,
                    head_hidden=agent.head_hidden, dueling=agent.dueling, layer_norm=agent.layer_norm)
