"""What `scripts/bench_env.py` runs; the script parses the flags and calls these. The script's own text:

Benchmark the training env stack against a bare LiDAR scan.
"""

from __future__ import annotations

import contextlib
import pathlib
import time

import jax
import jax.numpy as jnp

from lfjax.env import EnvConfig, EnvParams, GeometryDistribution, LeaderFollowerEnv, curriculum, eval_params, geometry, lidar
from lfjax.env.wrappers import AutoReset, AutoResetState, FrameStack, VmapEnv, make_training_env

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _best_time(fn, *args, repeats: int) -> float:
    jax.block_until_ready(fn(*args))  # compile + warm up
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(*args))
        best = min(best, time.perf_counter() - t0)
    return best


def _inputs(key: jax.Array, batch: int, steps: int, num_actions: int) -> tuple[jax.Array, jax.Array]:
    """Per-step env keys [K, 2] and uniformly random actions [K, B], drawn before the timed scan: the action
    source is the learner's business, not the env's, so its random draws stay out of the timing."""
    k_env, k_act = jax.random.split(key)
    keys = jax.random.split(k_env, steps)
    actions = jax.random.randint(k_act, (steps, batch), 0, num_actions, jnp.int32)
    return jax.block_until_ready((keys, actions))


def bench_env(batch: int, steps: int, repeats: int, episode: int = 20_000) -> dict:
    cfg = EnvConfig()
    env = make_training_env(cfg, frame_stack=3, num_envs=batch)
    st = curriculum.stage(curriculum.CurriculumConfig(), episode)
    dist = GeometryDistribution(curriculum.stage_base(st), st.strength)
    num_actions = cfg.num_actions

    @jax.jit
    def run(xs, state):
        def body(state, x):
            k_env, action = x
            state = env.step(k_env, state, action, dist)
            return state, (state.terminated | state.truncated).sum()

        state, dones = jax.lax.scan(body, state, xs)
        return state, dones.sum()

    key = jax.random.PRNGKey(0)
    state = jax.jit(env.reset)(key, dist)
    xs = _inputs(key, batch, steps, num_actions)
    t = _best_time(run, xs, state, repeats=repeats)
    _, dones = run(xs, state)
    return {
        "num_envs": batch,
        "scan_steps": steps,
        "seconds": t,
        "steps_per_s": batch * steps / t,
        "us_per_batched_step": 1e6 * t / steps,
        "episodes_ended_in_scan": int(dones),
    }


class _NoResetAutoReset(AutoReset):
    """AutoReset minus the reset (never restarts): isolates what the per-step reset costs."""

    def step(self, key, state, action, dist):
        s = self.env.step(key, state.env_state, action, state.params)
        info = {**s.info, "final_obs": s.obs}
        return AutoResetState(s, state.params, s.obs, s.reward, s.terminated, s.truncated, info)


def _scan_time(env, batch: int, steps: int, repeats: int, dist, reset_arg) -> float:
    """Best wall time per batched step of `env` under random actions, in µs."""

    @jax.jit
    def run(xs, state):
        return jax.lax.scan(lambda s, x: (env.step(x[0], s, x[1], dist), None), state, xs)[0]

    key = jax.random.PRNGKey(0)
    state = jax.jit(env.reset)(key, reset_arg)
    return 1e6 * _best_time(run, _inputs(key, batch, steps, 40), state, repeats=repeats) / steps


def _stage_geometries(batch: int, episode: int) -> tuple[GeometryDistribution, EnvParams]:
    """The curriculum's geometry distribution at `episode` and `batch` fixed geometries drawn from it."""
    st = curriculum.stage(curriculum.CurriculumConfig(), episode)
    dist = GeometryDistribution(curriculum.stage_base(st), st.strength)
    return dist, jax.vmap(dist.sample)(jax.random.split(jax.random.PRNGKey(2), batch))


def breakdown(batch: int, steps: int, repeats: int, episode: int = 20_000) -> dict:
    """Wall time per batched step of the training stack and of stacks with parts removed (best of `repeats`)."""
    cfg = EnvConfig()
    dist, params = _stage_geometries(batch, episode)
    base = LeaderFollowerEnv(cfg)
    out = {
        "full_stack": _scan_time(make_training_env(cfg, 3, batch), batch, steps, repeats, dist, dist),
        "without_autoreset_reset": _scan_time(VmapEnv(FrameStack(_NoResetAutoReset(base), 3), batch), batch, steps,
                                              repeats, dist, dist),
        "without_frame_stack": _scan_time(VmapEnv(AutoReset(base), batch), batch, steps, repeats, dist, dist),
        "bare_env_step": _scan_time(VmapEnv(base, batch, batched_params=True), batch, steps, repeats, params, params),
    }
    return {"num_envs": batch, "us_per_batched_step": out}


def bench_lidar(batch: int, steps: int, repeats: int) -> dict:
    cfg = EnvConfig()
    key = jax.random.PRNGKey(1)
    kx, kt = jax.random.split(key)
    pos0 = jax.random.uniform(kx, (batch, 2), jnp.float32, 0.5, 7.5)
    th0 = jax.random.uniform(kt, (batch,), jnp.float32, -jnp.pi, jnp.pi)
    # The hard segments, passed in as an argument (as the env's per-episode segments are traced, not constants
    # XLA could fold), one copy per pose like the env's batched geometry.
    segments = jnp.tile(geometry.wall_segments(eval_params("hard"))[None], (batch, 1, 1))
    scan_one = lambda p, h, s: lidar.lidar_scan(p, h, s, cfg.num_beams, cfg.fov, cfg.max_range)

    @jax.jit
    def run(pos, th, segments):
        def body(carry, _):
            pos, th, acc = carry
            r = jax.vmap(scan_one)(pos, th, segments)  # [B, 21]
            # Move every pose a little so the scan is not loop-invariant; keep every beam alive.
            return (pos + 1e-4, th + 1e-3, acc + r), None

        (pos, th, acc), _ = jax.lax.scan(body, (pos, th, jnp.zeros((batch, cfg.num_beams))), None, length=steps)
        return acc

    t = _best_time(run, pos0, th0, segments, repeats=repeats)
    return {"num_poses": batch, "scan_steps": steps, "seconds": t, "scans_per_s": batch * steps / t,
            "us_per_batched_scan": 1e6 * t / steps, "segments": "hard, traced, one copy per pose"}


@contextlib.contextmanager
def _trig_free():
    """While tracing inside this block, jnp's sin, cos, arctan2 and sinc are one cheap elementwise op each."""
    saved = jnp.sin, jnp.cos, jnp.arctan2, jnp.sinc
    jnp.sin, jnp.cos = (lambda x: 0.5 * x), (lambda x: 1.0 - x)
    jnp.arctan2, jnp.sinc = (lambda y, x: y - x), (lambda x: 1.0 - x)
    try:
        yield
    finally:
        jnp.sin, jnp.cos, jnp.arctan2, jnp.sinc = saved


def trig_bound(batch: int, steps: int, repeats: int, episode: int = 20_000) -> dict:
    """µs per batched step of the bare step and the full stack, real and with trigonometry made free, the
    two interleaved (real, free, real) so a drift of the machine shows."""
    cfg = EnvConfig()
    dist, params = _stage_geometries(batch, episode)
    stacks = {
        "bare_env_step": lambda: _scan_time(VmapEnv(LeaderFollowerEnv(cfg), batch, batched_params=True), batch,
                                            steps, repeats, params, params),
        "full_stack": lambda: _scan_time(make_training_env(cfg, 3, batch), batch, steps, repeats, dist, dist),
    }
    out = {}
    for name, timed in stacks.items():
        real = timed()
        with _trig_free():
            free = timed()
        out[name] = {"real_us": min(real, timed()), "trig_free_us": free}
    return {"num_envs": batch, "us_per_batched_step": out}
