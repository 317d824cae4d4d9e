"""String stability in the frequency domain (world.md §17): the leader drives straight on open ground with a
sinusoidal speed, and each link's spacing-error transfer |Γ_i(jω)| = |E_i(jω)| / |E_{i−1}(jω)| is read off
at the excitation's frequency; its peak over frequencies and links estimates ‖Γ(jω)‖∞ (≤ 1: string-stable,
errors do not grow down the platoon).

    freqs = np.geomspace(0.05, 2.0, 12)
    amp = spacing_amplitudes(EnvConfig(num_followers=8, follower_law="cacc", follower_topology="leader"), freqs)
    gains = link_gains(amp)                         # [F, N − 1]
    peak = float(gains.max())                       # the ‖Γ‖∞ estimate

Open ground: `LeaderFollowerEnv.drive` moves the robots with the leader's (v, ω) given directly, nothing
sensed or scored, so no wall is in the way however far the platoon drives.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from lfjax.env import geometry as geo
from lfjax.env.config import EnvConfig
from lfjax.env.env import LeaderFollowerEnv
from lfjax.env.params import EnvParams


@dataclasses.dataclass(frozen=True)
class Excitation:
    """The leader's scripted motion: straight ahead at v0 + amplitude·sin(ω t) after a warm-up at v0."""

    v0: float = 0.25  # m/s, the mean speed (below the followers' 0.45 m/s limit with the amplitude on top)
    amplitude: float = 0.1  # m/s
    warmup_s: float = 60.0  # s at v0 first, for the folded start chain to string out behind the leader
    periods: int = 3  # whole periods of the slowest frequency analysed after the warm-up


def spacing_errors(cfg: EnvConfig, frequencies: np.ndarray, excitation: Excitation = Excitation(),
                   params: EnvParams | None = None, key: jax.Array | None = None) -> tuple[np.ndarray, int]:
    """Each link's spacing ‖p_{i−1} − p_i‖ (p_0 the leader) at every step of one run per frequency →
    ([F, T, N], the first analysed step). `params` sets the channel (default: the fixed lossless one); one
    env key per run, the same for every frequency."""
    params = geo.fixed_geometry() if params is None else params
    key = jax.random.PRNGKey(0) if key is None else key
    warm = int(round(excitation.warmup_s / cfg.dt))
    steps = warm + int(np.ceil(excitation.periods * 2 * np.pi / float(np.min(frequencies)) / cfg.dt))
    env = LeaderFollowerEnv(cfg)

    def run(omega: jax.Array) -> jax.Array:
        def one(state, t):
            wave = jnp.where(t >= warm, jnp.sin(omega * (t - warm) * cfg.dt), 0.0)
            state = env.drive(jax.random.fold_in(key, t), state, excitation.v0 + excitation.amplitude * wave,
                              jnp.float32(0.0), params)
            robots = jnp.concatenate([state.leader[None, :2], state.follower[:, :2]])  # [N + 1, 2]
            d = robots[:-1] - robots[1:]
            return state, jnp.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)  # [N]

        return jax.lax.scan(one, env.reset(key, params), jnp.arange(steps))[1]  # [T, N]

    out = jax.jit(jax.vmap(run))(jnp.asarray(frequencies, jnp.float32))
    return np.asarray(out), warm


def amplitudes(spacing: np.ndarray, frequencies: np.ndarray, start: int, dt: float) -> np.ndarray:
    """|E_i(jω)| [F, N]: the amplitude of each link's spacing at its run's frequency, by a one-bin Fourier
    transform over the whole periods after `start` (the mean removed)."""
    out = np.zeros(spacing.shape[::2])
    for f, omega in enumerate(frequencies):
        period = 2 * np.pi / omega / dt  # steps
        whole = int(np.floor((spacing.shape[1] - start) / period) * period) or spacing.shape[1] - start
        e = spacing[f, start:start + whole]  # [M, N]
        e = e - e.mean(0)
        phase = np.exp(-1j * omega * dt * np.arange(whole))[:, None]
        out[f] = 2 * np.abs((e * phase).sum(0)) / whole
    return out


def spacing_amplitudes(cfg: EnvConfig, frequencies: np.ndarray, excitation: Excitation = Excitation(),
                       params: EnvParams | None = None, key: jax.Array | None = None) -> np.ndarray:
    """`amplitudes` of `spacing_errors` → [F, N]."""
    spacing, start = spacing_errors(cfg, frequencies, excitation, params, key)
    return amplitudes(spacing, frequencies, start, cfg.dt)


# m: a spacing-error amplitude below 1 cm is nothing to amplify (far below the 0.5 m between bodies at d_des)
FLOOR = 0.01


def link_gains(amp: np.ndarray, floor: float = FLOOR) -> np.ndarray:
    """|Γ_i(jω)| = |E_i| / |E_{i−1}| for links i = 2..N → [F, N − 1] (follower 1's error has no error before
    it to compare with); an error below `floor` counts as `floor`, so a link that passes no error on reads 0
    to 1 rather than noise over noise."""
    return np.maximum(amp[:, 1:], floor) / np.maximum(amp[:, :-1], floor) * (amp[:, 1:] >= floor)


def tail_ratio(amp: np.ndarray) -> float:
    """The largest error amplitude of any follower over follower 1's, over every frequency: ≤ 1 when no
    follower swings more than the first (the platoon-wide bound, whatever the path between them)."""
    return float(amp.max(0)[1:].max() / max(amp.max(0)[0], 1e-12)) if amp.shape[1] > 1 else 0.0
