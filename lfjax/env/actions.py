"""Discrete (v, ω) action tables of the leader: golden-ratio (paper eq. 1–2) and uniform (ablation).

Both tables are [40, 2] arrays of (v [m/s], ω [rad/s]), v-major: index = i_v * 8 + i_ω, with v ascending
and ω ascending. There is no ω = 0 action; that is the paper's design.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

PHI = (1.0 + 5.0**0.5) / 2.0
NUM_V = 5
NUM_OMEGA = 8
NUM_ACTIONS = NUM_V * NUM_OMEGA
V_MAX = 0.5
OMEGA_MAX = 1.0


def _table(v: np.ndarray, omega: np.ndarray) -> jnp.ndarray:
    vv, ww = np.meshgrid(v, omega, indexing="ij")  # [5, 8] each, v-major
    return jnp.asarray(np.stack([vv.ravel(), ww.ravel()], axis=-1), dtype=jnp.float32)  # [40, 2]


def golden_ratio_actions() -> jnp.ndarray:
    """v ∈ {0, 0.5φ⁻³, 0.5φ⁻², 0.5φ⁻¹, 0.5}, ω ∈ {±φ⁻³, ±φ⁻², ±φ⁻¹, ±1} → [40, 2]."""
    v = V_MAX * np.array([0.0, PHI**-3, PHI**-2, PHI**-1, 1.0])
    pos = OMEGA_MAX * np.array([PHI**-3, PHI**-2, PHI**-1, 1.0])
    omega = np.concatenate([-pos[::-1], pos])
    return _table(v, omega)


def uniform_actions() -> jnp.ndarray:
    """v = linspace(0, 0.5, 5), ω = linspace(−1, 1, 8) → [40, 2] (the No-Golden-Ratio ablation)."""
    return _table(np.linspace(0.0, V_MAX, NUM_V), np.linspace(-OMEGA_MAX, OMEGA_MAX, NUM_OMEGA))


ACTION_TABLES = {"golden_ratio": golden_ratio_actions, "uniform": uniform_actions}


def action_table(name: str) -> jnp.ndarray:
    """Look up an action table by name (`golden_ratio` or `uniform`)."""
    if name not in ACTION_TABLES:
        raise ValueError(f"action_table must be one of {sorted(ACTION_TABLES)}, got {name!r}")
    return ACTION_TABLES[name]()
