"""The Q-network of an exported lfjax policy in plain numpy: the same function as `lfjax.learners.networks.QNetwork`.

    q = q_values(weights, shape, obs)   # obs [B, 36·frame_stack] → Q [B, num_actions]

Torso: `num_layers` × [Dense(hidden) → LayerNorm → ReLU] (LayerNorm optional); head: dueling
Q = V + A − mean_a A with V = Dense(1)(ReLU(Dense(head_hidden)(x))) and A = Dense(A)(ReLU(Dense(head_hidden)(x))),
or plain Q = Dense(A)(ReLU(Dense(head_hidden)(x))). LayerNorm is flax's default: epsilon 1e-6, statistics
E[x] and Var = max(E[x²] − E[x]², 0) over the feature axis, then scale and bias.

Computed in float32 with flax's order of operations, so the rounding follows lfjax's: on 10,240 recorded
observations of each exported headline policy, max |ΔQ| ≤ 3.9e-5 against lfjax at |Q| ≈ 120 (exact float64
arithmetic differs from lfjax's float32 by up to 1.4e-4 there; most of it is rounding that both float32
computations share).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

LAYER_NORM_EPSILON = 1e-6  # flax.linen.LayerNorm's default


def weight_names(num_layers: int, dueling: bool, layer_norm: bool) -> list[str]:
    """The array names of `weights.npz` for a network shape, torso first, then the head."""
    names = []
    for i in range(num_layers):
        names += [f"torso{i}_kernel", f"torso{i}_bias"]
        if layer_norm:
            names += [f"torso{i}_ln_scale", f"torso{i}_ln_bias"]
    heads = ("value_hidden", "value_out", "adv_hidden", "adv_out") if dueling else ("head_hidden", "head_out")
    for h in heads:
        names += [f"{h}_kernel", f"{h}_bias"]
    return names


def expected_shapes(shape: Mapping) -> dict[str, tuple[int, ...]]:
    """name → array shape for a network description (`input_dim`, `hidden`, `num_layers`, `head_hidden`,
    `num_actions`, `dueling`, `layer_norm`)."""
    d_in, h, hh, a = int(shape["input_dim"]), int(shape["hidden"]), int(shape["head_hidden"]), int(shape["num_actions"])
    out: dict[str, tuple[int, ...]] = {}
    for i in range(int(shape["num_layers"])):
        out[f"torso{i}_kernel"], out[f"torso{i}_bias"] = (d_in if i == 0 else h, h), (h,)
        if shape["layer_norm"]:
            out[f"torso{i}_ln_scale"], out[f"torso{i}_ln_bias"] = (h,), (h,)
    last = h if int(shape["num_layers"]) > 0 else d_in
    outs = {"value_out": 1, "adv_out": a} if shape["dueling"] else {"head_out": a}
    for name, width in outs.items():
        hidden = name.replace("_out", "_hidden")
        out[f"{hidden}_kernel"], out[f"{hidden}_bias"] = (last, hh), (hh,)
        out[f"{name}_kernel"], out[f"{name}_bias"] = (hh, width), (width,)
    return out


def check_weights(weights: Mapping[str, np.ndarray], shape: Mapping) -> None:
    """Raise `ValueError` naming the array if `weights` lacks one the shape needs or has the wrong shape."""
    want = expected_shapes(shape)
    missing = sorted(set(want) - set(weights))
    if missing:
        raise ValueError(f"weights lack the arrays {missing}")
    for name, s in want.items():
        if tuple(weights[name].shape) != s:
            raise ValueError(f"weights[{name!r}] has shape {tuple(weights[name].shape)}, expected {s}")


def dense(x: np.ndarray, kernel: np.ndarray, bias: np.ndarray) -> np.ndarray:
    """x [B, I] @ kernel [I, O] + bias [O] → [B, O]."""
    return x @ kernel + bias


def layer_norm(x: np.ndarray, scale: np.ndarray, bias: np.ndarray, epsilon: float = LAYER_NORM_EPSILON) -> np.ndarray:
    """flax LayerNorm over the last axis, in its order: mean and fast variance E[x²] − E[x]² (clipped at 0),
    then (x − mean) · (rsqrt(var + ε) · scale) + bias → same shape as x."""
    mean = x.mean(-1, keepdims=True)  # [B, 1]
    var = np.maximum((x * x).mean(-1, keepdims=True) - mean * mean, 0)  # [B, 1]
    mul = (1 / np.sqrt(var + x.dtype.type(epsilon))) * scale  # [B, hidden]
    return (x - mean) * mul + bias


def relu(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0)


def q_values(weights: Mapping[str, np.ndarray], shape: Mapping, obs: np.ndarray) -> np.ndarray:
    """obs [B, input_dim] (or [input_dim]) → Q [B, num_actions] (or [num_actions]) float32."""
    x = np.asarray(obs, np.float32)
    single = x.ndim == 1
    x = x[None] if single else x  # [B, D]
    if x.ndim != 2 or x.shape[1] != int(shape["input_dim"]):
        raise ValueError(f"obs must have shape [B, {shape['input_dim']}], got {tuple(np.shape(obs))}")
    w = lambda name: np.asarray(weights[name], np.float32)  # noqa: E731
    eps = float(shape.get("layer_norm_epsilon", LAYER_NORM_EPSILON))
    for i in range(int(shape["num_layers"])):
        x = dense(x, w(f"torso{i}_kernel"), w(f"torso{i}_bias"))  # [B, hidden]
        if shape["layer_norm"]:
            x = layer_norm(x, w(f"torso{i}_ln_scale"), w(f"torso{i}_ln_bias"), eps)
        x = relu(x)
    branch = lambda h: dense(relu(dense(x, w(f"{h}_hidden_kernel"), w(f"{h}_hidden_bias"))),  # noqa: E731
                             w(f"{h}_out_kernel"), w(f"{h}_out_bias"))
    if shape["dueling"]:
        value, adv = branch("value"), branch("adv")  # [B, 1], [B, A]
        q = value + adv - adv.mean(-1, keepdims=True)  # eq. 3, in flax's order: (V + A) − mean A
    else:
        q = branch("head")  # [B, A]
    return q[0] if single else q
