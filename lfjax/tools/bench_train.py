"""What `scripts/bench_train.py` runs; the script parses the flags and calls these. The script's own text:

Benchmark the learners. DQN: compile time, bare DDQN update, fused vector step, PER overhead, env-steps/s
for 1 seed (the unbatched program `run_experiment` uses for one seed; a vmapped [1] batch is reported beside
it) and 5 vmapped seeds, and an extrapolation to the paper's 40k episodes. PQN: env-steps/s of one whole
iteration (rollout + Q(λ) targets + updates) for one seed and its split between the three.
"""

from __future__ import annotations

import time
from pathlib import Path

import jax
import jax.numpy as jnp
import optax

from lfjax.experiment import over_seeds
from lfjax.learners.dqn import DQNLearner, dqn_loss, update_target

ROOT = Path(__file__).resolve().parents[2]


def _timer(fn):
    """A zero-argument callable → seconds of one `fn()` run to completion."""

    def once() -> float:
        t = time.perf_counter()
        jax.block_until_ready(fn())
        return time.perf_counter() - t

    return once


def interleaved(timers: dict, repeats: int) -> dict[str, list[float]]:
    """Run every timer once per round, `repeats` rounds: slow phases of a shared VM hit all of them alike,
    so ratios taken within a round are steadier than ratios of separately taken minima."""
    times = {name: [] for name in timers}
    for _ in range(repeats):
        for name, once in timers.items():
            times[name].append(once())
    return times


def _filled(learner: DQNLearner, seeds: int, warm_chunks: int = 2, vmap_one: bool = False):
    """A carry ([seeds, ...]) whose replay is past warm-up, so every step does an update. The program is the
    one `run_experiment` compiles (`over_seeds`: unbatched for one seed) unless `vmap_one` forces vmap."""
    keys = jnp.stack([jax.random.PRNGKey(s) for s in range(seeds)])
    lift = (lambda f: jax.vmap(f)) if vmap_one else (lambda f: over_seeds(f, seeds))
    carry = jax.jit(lift(learner.init))(keys)
    chunk = jax.jit(lift(learner.chunk))
    t = time.perf_counter()
    compiled = chunk.lower(carry).compile()
    compile_s = time.perf_counter() - t
    for _ in range(warm_chunks):
        carry, _ = compiled(carry)
    return carry, compiled, compile_s


def bench_fused(config, seeds: int, vmap_one: bool = False):
    """(timer of one chunk of the whole fused training step, compile seconds)."""
    learner = DQNLearner(config)
    carry, compiled, compile_s = _filled(learner, seeds, vmap_one=vmap_one)
    holder = {"c": carry}

    def run():
        holder["c"], m = compiled(holder["c"])
        return m

    return _timer(run), compile_s


def bench_bare_update(config, steps: int, one_online_pass: bool = False):
    """Timer of `steps` bare DDQN updates (sample-free: a fixed batch of 128; loss, grads, Adam, soft target);
    `one_online_pass`: the online network over [s; s′] in one pass of 256 rows instead of two of 128."""
    learner = DQNLearner(config)
    carry, compiled, _ = _filled(learner, 1, warm_chunks=1)
    c = jax.tree_util.tree_map(lambda x: x[0], carry)
    _, batch, w = learner.replay.sample(c.replay, jax.random.PRNGKey(0), config.replay.batch_size, 0.4)
    a = config.agent

    def run_scan(ts, batch, w):  # the batch is an argument, not a constant XLA could fold into the update
        def one(ts, _):
            (loss, aux), grads = jax.value_and_grad(dqn_loss, has_aux=True)(
                ts.params, ts.target_params, batch, w, learner.network.apply, a.gamma, a.double_q, a.huber_delta,
                one_online_pass)
            upd, opt = learner.optimizer.update(grads, ts.opt_state, ts.params)
            ts = ts.replace(params=optax.apply_updates(ts.params, upd), opt_state=opt, updates=ts.updates + 1)
            return update_target(ts, a.target_update, a.tau, a.hard_update_every), loss

        return jax.lax.scan(one, ts, None, length=steps)

    run_scan = jax.jit(run_scan)
    jax.block_until_ready(run_scan(c.train, batch, w))
    return _timer(lambda: run_scan(c.train, batch, w))


def bench_sample(config, prioritized: bool, steps: int):
    """Timer of `steps` replay samples (+ priority updates for PER) of a full-size buffer."""
    from dataclasses import replace

    cfg = replace(config, replay=replace(config.replay, prioritized=prioritized))
    learner = DQNLearner(cfg)
    rb = learner.replay
    state = rb.init()
    state = state.replace(size=jnp.int32(cfg.replay.capacity),
                          priority=jax.random.uniform(jax.random.PRNGKey(0), (cfg.replay.capacity,)) + 0.01)

    def one(s, k):
        idx, batch, w = rb.sample(s, k, cfg.replay.batch_size, 0.5)
        s = rb.update_priorities(s, idx, jnp.abs(batch.reward) + w)
        return s, jnp.sum(batch.obs[:, 0])

    run_scan = jax.jit(lambda s, key: jax.lax.scan(one, s, jax.random.split(key, steps)))
    jax.block_until_ready(run_scan(state, jax.random.PRNGKey(1)))
    return _timer(lambda: run_scan(state, jax.random.PRNGKey(1)))


def bench_pqn(config, repeats: int, trained_params=None) -> dict:
    """PQN for one seed (the unbatched program): env steps/s of a whole iteration and the split between
    acting (the rollout: network forward + env step), targets (the next-state pass + reverse scan) and
    updates (epochs × minibatches), each timed as its own compiled program on a trained-for-a-while carry."""
    from lfjax.learners.pqn import PQNLearner

    learner = PQNLearner(config)
    timers, compile_s, params = _pqn_timers(learner, config, trained_params)
    times = interleaved(timers, repeats)
    best = {k: min(v) for k, v in times.items()}
    return _pqn_numbers(best, config, learner.rollout_size, params, compile_s, repeats)


def _pqn_timers(learner, config, trained_params=None) -> tuple[dict, float, dict]:
    """(timers of a whole iteration, acting, targets, updates and, with validation on, one validation of the
    carry's and of `trained_params`' parameters, each compiled and warmed; the iteration's compile seconds; the
    carry's parameters)."""
    t = time.perf_counter()
    iteration = jax.jit(learner.iteration).lower(jax.eval_shape(learner.init, jax.random.PRNGKey(0))).compile()
    compile_s = time.perf_counter() - t
    c = jax.jit(learner.init)(jax.random.PRNGKey(0))
    for _ in range(3):
        c, _ = iteration(c)
    key, eps = jax.random.PRNGKey(1), jnp.float32(0.1)
    rollout = jax.jit(learner.rollout)
    lam = config.pqn.lam
    targets = jax.jit(lambda params, traj: learner.targets(params, traj, lam))
    update = jax.jit(lambda ts, traj, target, key: learner.update(ts, traj, target, key, learner.optimizer))
    _, traj, _ = rollout(c.train.params, c.env_state, key, eps)
    target = targets(c.train.params, traj)
    holder = {"c": c}

    def whole():
        holder["c"], m = iteration(holder["c"])
        return m

    timers = {"iteration": _timer(whole),
              "acting": _timer(lambda: rollout(c.train.params, c.env_state, key, eps)),
              "targets": _timer(lambda: targets(c.train.params, traj)),
              "updates": _timer(lambda: update(c.train, traj, target, key))}
    for once in timers.values():  # compile and warm each
        once()
    if config.run.validate_every:  # one validation of this seed (both geometries), as the host loop runs it
        from lfjax.validator import Validator

        validate = jax.jit(Validator(config, learner.network).success)
        for name, params in (("validation", c.train.params), ("validation_trained", trained_params)):
            if params is not None:
                timers[name] = _timer(lambda p=params: validate(p, jnp.int32(0), jnp.int32(0)))
                timers[name]()
    return timers, compile_s, c.train.params


def _pqn_numbers(best: dict[str, float], config, n: int, params: dict, compile_s: float, repeats: int) -> dict:
    """The PQN record of the fastest round of each timer (`best`, seconds); `n`: env steps per iteration."""
    parts = best["acting"] + best["targets"] + best["updates"]
    flops = _iteration_flops(params, config)
    peak = matmul_peak(repeats)
    return {
        "pqn_network_flops_per_row": flops["per_row"],
        "pqn_iteration_gflop": round(flops["iteration"] / 1e9, 3),
        "pqn_iteration_gflops_achieved": round(flops["iteration"] / best["iteration"] / 1e9, 1),
        "pqn_updates_gflops_achieved": round(flops["updates"] / best["updates"] / 1e9, 1),
        "matmul_peak_gflops": peak,
        "pqn_updates_over_matmul_peak": round(flops["updates"] / best["updates"] / 1e9 / max(peak.values()), 3),
        "flops_means": "the network's dense layers only (2·in·out per row and layer; LayerNorm, the env step and "
                       "the optimizer left out): per env step one forward pass acting, one for the targets, and "
                       "per epoch a forward and a backward (2× forward) pass",
        "pqn_config": {"num_envs": config.num_envs, "rollout_steps": config.pqn.rollout_steps,
                       "epochs": config.pqn.epochs, "minibatches": config.pqn.minibatches,
                       "hidden": config.agent.hidden, "num_layers": config.agent.num_layers},
        "pqn_compile_s": round(compile_s, 2),
        "pqn_iteration_ms": round(1e3 * best["iteration"], 2),
        "pqn_env_steps_per_s_1seed": round(n / best["iteration"]),
        "pqn_split_ms": {k: round(1e3 * best[k], 2) for k in ("acting", "targets", "updates")},
        "pqn_split_fraction": {k: round(best[k] / parts, 3) for k in ("acting", "targets", "updates")},
        "pqn_parts_over_iteration": round(parts / best["iteration"], 3),
        "pqn_acting_env_steps_per_s": round(n / best["acting"]),
        **({"pqn_validation_ms": {"untrained": round(1e3 * best["validation"], 1),
                                  **({"trained": round(1e3 * best["validation_trained"], 1)}
                                     if "validation_trained" in best else {})},
            "pqn_validation_means": f"one validation of one seed: {config.run.validate_episodes} greedy episodes on "
                                    "each of Hard and fresh geometries; untrained: the carry after 3 iterations "
                                    "(episodes end at a wall or the time limit), trained: --pqn-policy's parameters",
            "pqn_chunk_iterations": config.run.chunk_steps // config.pqn.rollout_steps,
            "pqn_validate_every_chunks": config.run.validate_every} if "validation" in best else {}),
    }


def _iteration_flops(params: dict, config) -> dict:
    """Multiply-add FLOPs of one PQN iteration's network passes (see `flops_means` in the output)."""
    kernels = [x for x in jax.tree_util.tree_leaves(params) if x.ndim == 2]  # Dense kernels [in, out]
    per_row = int(sum(2 * k.shape[0] * k.shape[1] for k in kernels))
    rows = config.num_envs * config.pqn.rollout_steps
    updates = 3 * per_row * rows * config.pqn.epochs  # forward + backward over every transition, per epoch
    return {"per_row": per_row, "updates": updates, "iteration": 2 * per_row * rows + updates}


def matmul_peak(repeats: int) -> dict[str, float]:
    """GFLOP/s of one float32 matmul on this machine, at the PQN update's layer shape and at a large square one
    (the fastest of `repeats` timed calls of 10 products each, in this run)."""
    out = {}
    for m, k in ((1024, 256), (2048, 2048)):  # x [m, k] times w [k, k], ten times in a chain (none can be skipped)
        x = jax.random.normal(jax.random.PRNGKey(0), (m, k), jnp.float32)
        w = jax.random.normal(jax.random.PRNGKey(1), (k, k), jnp.float32) / k
        f = jax.jit(lambda x, w: jax.lax.fori_loop(0, 10, lambda i, y: y @ w, x))
        f(x, w).block_until_ready()
        best = min(_timer(lambda x=x, w=w, f=f: f(x, w))() for _ in range(max(repeats, 3)))
        out[f"{m}x{k}x{k}"] = round(10 * 2 * m * k * k / best / 1e9, 1)
    return out


def bench_dqn(config, chunk_steps: int, repeats: int) -> dict:
    """The DQN record: compile time, bare DDQN update (and with one online pass over [s; s′]), the fused step for
    1 seed (unbatched, and a vmapped [1] batch) and 5 vmapped seeds, PER overhead, replay sampling, env steps/s
    and the extrapolation to the config's episodes; ms per vector step of the fastest of `repeats` rounds."""
    timers, compile_s, compile5_s = _dqn_timers(config, chunk_steps)
    times = interleaved(timers, repeats)
    ms = {k: 1e3 * min(v) / chunk_steps for k, v in times.items()}  # fastest round: least disturbed
    round_ratio = sorted(f / b for f, b in zip(times["fused"], times["bare"]))
    fused_ms, bare_ms, fused5_ms = ms["fused"], ms["bare"], ms["fused_5seeds"]

    e = config.num_envs
    sps1 = e / (fused_ms / 1e3)
    sps5 = 5 * e / (fused5_ms / 1e3)
    # 40k episodes at L steps each take 40k·L env steps = 40k·L/num_envs vector steps.
    minutes = {f"L{L}": round(config.episodes * L / e * fused_ms / 1e3 / 60, 1) for L in (150, 190, 500)}
    minutes5 = {f"L{L}": round(config.episodes * L / e * fused5_ms / 1e3 / 60, 1) for L in (150, 190, 500)}
    return {
        "compile_s": round(compile_s, 2),
        "compile_s_5seeds": round(compile5_s, 2),
        "bare_update_ms": round(bare_ms, 3),
        "fused_step_ms": round(fused_ms, 3),
        "bare_update_ms_one_online_pass": round(ms["bare_one_pass"], 3),
        "one_online_pass_change": round(ms["bare_one_pass"] / bare_ms - 1, 3),
        "fused_over_bare": round(fused_ms / bare_ms, 3),
        "fused_over_bare_per_round": {"min": round(round_ratio[0], 3),
                                      "median": round(round_ratio[len(round_ratio) // 2], 3),
                                      "max": round(round_ratio[-1], 3)},
        "fused_step_ms_uniform_replay": round(ms["fused_uniform"], 3),
        "fused_step_ms_vmapped_1seed": round(ms["fused_vmapped_1seed"], 3),
        "per_overhead": round(fused_ms / ms["fused_uniform"] - 1, 3),
        "per_sample_update_ms": round(ms["per_sample"], 3),
        "uniform_sample_ms": round(ms["uniform_sample"], 3),
        "env_steps_per_s_1seed": round(sps1),
        "env_steps_per_s_5seeds": round(sps5),
        "fused_step_ms_5seeds": round(fused5_ms, 3),
        "fused_step_ms_per_seed_at_5seeds": round(fused5_ms / 5, 3),
        "minutes_per_seed_40k_episodes": minutes,
        "minutes_for_5_vmapped_seeds_40k_episodes": minutes5,
        "extrapolation": "40k episodes × L env steps / 12 envs vector steps × fused_step_ms; L = mean episode "
                         "length in env steps (190 ≈ a successful Hard episode, 500 = every episode times out)",
        "timing": "every timer once per round, `repeats` interleaved rounds; ms = the fastest round",
    }


def _dqn_timers(config, chunk_steps: int) -> tuple[dict, float, float]:
    """(the DQN timers, each of `chunk_steps` vector steps; compile seconds for 1 seed and for 5)."""
    from dataclasses import replace

    uniform = replace(config, replay=replace(config.replay, prioritized=False))
    fused, compile_s = bench_fused(config, 1)
    fused5, compile5_s = bench_fused(config, 5)
    timers = {
        "fused": fused, "bare": bench_bare_update(config, chunk_steps),
        "bare_one_pass": bench_bare_update(config, chunk_steps, one_online_pass=True),
        "fused_uniform": bench_fused(uniform, 1)[0], "fused_vmapped_1seed": bench_fused(config, 1, vmap_one=True)[0],
        "fused_5seeds": fused5,
        "per_sample": bench_sample(config, True, chunk_steps),
        "uniform_sample": bench_sample(config, False, chunk_steps),
    }
    return timers, compile_s, compile5_s


def _repo_path(path: str) -> str:
    """A path inside the repository as it is written from its root (result files name no machine's folders)."""
    p = Path(path).resolve()
    return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else path
