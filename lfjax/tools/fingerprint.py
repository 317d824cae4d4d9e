"""What `scripts/fingerprint.py` runs; the script parses the flags and calls these. The script's own text:

The program's bits as hashes: for a refactor that must change nothing, run this before and after and compare.
"""

from __future__ import annotations

import hashlib
import json

import jax
import jax.numpy as jnp
import numpy as np

import lfjax
from lfjax.config import load_config
from lfjax.env import geometry as geo
from lfjax.env.config import EnvConfig
from lfjax.env.env import LeaderFollowerEnv
from lfjax.learners import make_learner
from lfjax.policy import Policy

TINY_PQN = {"num_envs": 16, "run": {"chunk_steps": 64}, "agent": {"hidden": 32, "head_hidden": 16},
            "pqn": {"rollout_steps": 32, "minibatches": 4, "total_env_steps": 100_000}}
TRAIN_CASES = {
    "dqn_smoke": ("smoke", {}),
    "dqn_nstep_uniform_hard": ("smoke", {"replay": {"n_step": 3, "prioritized": False},
                                         "agent": {"target_update": "hard", "hard_update_every": 20}}),
    "pqn": ("pqn", TINY_PQN),
    "pqn_curriculum": ("pqn_curriculum", {**TINY_PQN, "curriculum": {"phase1_end": 5, "phase2_end": 10}}),
    "pqn_faults": ("pqn_faults", TINY_PQN),
    "pqn_dynamics": ("pqn_dynamics", TINY_PQN),
    "pqn_platoon": ("pqn_platoon", TINY_PQN),
}
ENV_CASES = {
    "default": {},
    "goal_body": {"target_mode": "goal", "collision_mode": "body"},
    "faults": {"faults": {"enabled": True, "randomise": True, "lidar_noise": 0.05, "beam_dropout": 0.2,
                          "dropout_zero": 0.5, "scan_offset": 0.1, "v_noise": 0.05, "omega_noise": 0.2,
                          "slip": 0.3, "latency": 2, "odom_drift": 0.005}},
    "dynamics": {"velocity_obs": True, "dynamics": {"enabled": True, "accel_min": 0.25, "accel_max": 20.0,
                                                    "alpha_min": 0.8, "alpha_max": 50.0, "lag_max": 0.15,
                                                    "tau_max": 0.1}},
    # the law and topology these were recorded with (N > 1 now defaults to leader and dcacc)
    "predecessor4": {"num_followers": 4, "follower_topology": "predecessor", "follower_law": "pd"},
    "leader3_platoon": {"num_followers": 3, "follower_topology": "leader", "follower_law": "pd", "success_mode": "platoon",
                        "follower_obs": "first_and_last"},
}
STEPS = 200


NEW_FIELDS: set[str] = set()  # --new-field: leaves of fields added since the file compared against, left out


def tree_hash(tree) -> str:
    """SHA-256 over (path, dtype, shape, bytes) of every leaf, in path order: a moved field, a renamed class or
    a reordered dataclass leaves it unchanged; a renamed field or any changed bit does not."""
    h = hashlib.sha256()
    leaves, _ = jax.tree_util.tree_flatten_with_path(jax.device_get(tree))
    leaves = [(p, x) for p, x in leaves if not any(getattr(k, "name", getattr(k, "key", None)) in NEW_FIELDS
                                                   for k in p)]
    for path, leaf in sorted(leaves, key=lambda x: jax.tree_util.keystr(x[0])):
        a = np.ascontiguousarray(leaf)
        h.update(f"{jax.tree_util.keystr(path)}|{a.dtype}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def env_config(over: dict) -> EnvConfig:
    return load_config("paper", {"env": over}).env


def train_cases() -> tuple[dict[str, str], dict]:
    out, carries = {}, {}
    for name, (config, over) in TRAIN_CASES.items():
        learner = make_learner(load_config(config, over))
        chunk = jax.jit(learner.chunk)
        carry = learner.init(jax.random.PRNGKey(7))
        metrics = []
        for _ in range(2):
            carry, m = chunk(carry)
            metrics.append(m)
        out[f"train/{name}"] = tree_hash((carry, metrics))
        carries[name] = (learner, carry)
        print(f"train/{name}", out[f"train/{name}"][:16], flush=True)
    return out, carries


def env_cases() -> dict[str, str]:
    out = {}
    rng = np.random.default_rng(5)
    actions = jnp.asarray(np.repeat(rng.integers(0, 40, STEPS // 4), 4), jnp.int32)  # [STEPS]
    for name, over in ENV_CASES.items():
        env = LeaderFollowerEnv(env_config(over))
        for geometry in ("hard", "generalization"):
            key = jax.random.PRNGKey(11)
            params = geo.as_distribution(geometry).sample(key)
            if env.config.num_followers > 1:  # a lossy channel with a varying delay
                params = params.replace(packet_loss=jnp.float32(0.3), delay_min=jnp.int32(1))

            def run(params, key, env=env):
                s0 = env.reset(key, params)

                def one(s, x):
                    t, a = x
                    s = env.step(jax.random.fold_in(key, t), s, a, params)
                    return s, s

                _, states = jax.lax.scan(one, s0, (jnp.arange(STEPS), actions))
                return s0, states

            out[f"env/{name}/{geometry}"] = tree_hash(jax.jit(run)(params, key))
            print(f"env/{name}/{geometry}", out[f"env/{name}/{geometry}"][:16], flush=True)
    return out


def evaluate_cases(carries: dict) -> dict[str, str]:
    out = {}
    learner, carry = carries["pqn"]
    cfg = learner.config
    policy = Policy(carry.train.params, learner.network, cfg.frame_stack, cfg.env)
    settings = {"nominal": {}, "faults": {"faults": {"lidar_noise": 0.05, "beam_dropout": 0.2, "latency": 1}},
                "sluggish": {"dynamics": "sluggish"}}
    for name, kw in settings.items():
        for geometry in ("hard", "generalization"):
            m = lfjax.evaluate(policy, geometry, num_episodes=16, key=jax.random.PRNGKey(3), **kw)
            text = json.dumps(m, sort_keys=True, default=lambda x: np.asarray(x).tolist())
            out[f"evaluate/{name}/{geometry}"] = hashlib.sha256(text.encode()).hexdigest()
            print(f"evaluate/{name}/{geometry}", out[f"evaluate/{name}/{geometry}"][:16], flush=True)
    return out
