"""Benchmark the training env stack against a bare LiDAR scan.

    .venv/bin/python scripts/bench_env.py [--out results/bench_env.json] [--steps 200] [--batches 12 4096]

Measures, on the default JAX device:
- env steps/s of `make_training_env(EnvConfig(), frame_stack=3, num_envs=B)` (EpisodeStats ∘ VmapEnv ∘ FrameStack
  ∘ AutoReset; `results/bench_env.json` predates EpisodeStats, whose bookkeeping was in the learner's step then)
  stepped with uniformly random actions under the curriculum stage of episode 20,000, inside one jitted
  `lax.scan` of K steps (steps/s = B·K / time, best of `--repeats` after a warm-up compile); the actions and
  per-step keys are drawn before the scan, so only the env stack is timed;
- the same K-step scan of a bare vmapped `lidar_scan` over B = 4096 poses on the hard geometry (segments passed
  as traced arguments, one copy per pose, like the env's per-episode geometry; the poses move every step and
  every beam is accumulated, so XLA can neither hoist nor prune the scan), and the ratio
  time(env step) / time(LiDAR scan);
- with `--breakdown`, the time per batched step of the stack with parts removed (AutoReset's reset, FrameStack,
  both), to show where the time goes;
- with `--trig-bound`, the bare step and the full stack traced with `jnp.sin/cos/arctan2/sinc` each replaced
  by one cheap elementwise op (wrong physics, otherwise the same program): a lower bound on what a
  trigonometry-free formulation (heading carried as (cos, sin), rotations by precomputed or polynomial
  factors) could cost. Not an env anyone should run; it sizes a redesign before anyone builds it.
Writes the numbers with the jax version, device, CPU count, date and git commit to `--out`.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import json
import os
import pathlib
import sys
import time

import jax
import jax.numpy as jnp

from lfjax.env import EnvConfig, EnvParams, GeometryDistribution, LeaderFollowerEnv, curriculum, eval_params, geometry, lidar
from lfjax.env.wrappers import AutoReset, AutoResetState, FrameStack, VmapEnv, make_training_env
from lfjax.provenance import git_commit, host_cpu, package_dirty

ROOT = pathlib.Path(__file__).resolve().parents[1]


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "results" / "bench_env.json"))
    ap.add_argument("--steps", type=int, default=200, help="K, env steps per jitted scan")
    ap.add_argument("--batches", type=int, nargs="+", default=[12, 4096])
    ap.add_argument("--lidar-batch", type=int, default=4096)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--breakdown", action="store_true", help="also time the stack with parts removed")
    ap.add_argument("--trig-bound", action="store_true", help="also time bare step and stack with free trigonometry")
    args = ap.parse_args()

    envs = []
    for b in args.batches:
        r = bench_env(b, args.steps, args.repeats)
        envs.append(r)
        print(f"env   B={b:5d}: {r['steps_per_s'] / 1e6:8.3f} M steps/s  ({r['us_per_batched_step']:.1f} us per step)")
    lid = bench_lidar(args.lidar_batch, args.steps, args.repeats)
    print(f"lidar B={args.lidar_batch:5d}: {lid['scans_per_s'] / 1e6:8.3f} M scans/s "
          f"({lid['us_per_batched_scan']:.1f} us per scan)")
    same = [r for r in envs if r["num_envs"] == args.lidar_batch]
    ratio = same[0]["us_per_batched_step"] / lid["us_per_batched_scan"] if same else None
    if ratio is not None:
        print(f"env step / bare LiDAR scan at B={args.lidar_batch}: {ratio:.2f}x")
    parts = None
    if args.breakdown:
        parts = breakdown(args.lidar_batch, args.steps, args.repeats)
        for k, v in parts["us_per_batched_step"].items():
            print(f"  time per batched step, {k:24s} {v:9.1f} us")
    bound = None
    if args.trig_bound:
        bound = trig_bound(args.lidar_batch, args.steps, args.repeats)
        for k, v in bound["us_per_batched_step"].items():
            print(f"  {k:14s} real {v['real_us']:8.1f} us ({v['real_us'] / lid['us_per_batched_scan']:.2f}x the scan), "
                  f"trigonometry free {v['trig_free_us']:8.1f} us ({v['trig_free_us'] / lid['us_per_batched_scan']:.2f}x)")
    out = {
        "env": envs,
        "breakdown": parts,
        "trig_free_bound": bound,
        "lidar": lid,
        "env_step_over_lidar": ratio,
        "targets": {"steps_per_s_at_4096": 5e5, "env_step_over_lidar_max": 3.0},
        "jax_version": jax.__version__,
        "device": str(jax.devices()[0]),
        "platform": jax.default_backend(),
        "cpu_count": os.cpu_count(),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "command": "python scripts/bench_env.py " + " ".join(sys.argv[1:]), "git_commit": git_commit(), "cpu": host_cpu(),
        "git_dirty_lfjax": package_dirty(),  # uncommitted changes to the package
    }
    path = pathlib.Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
