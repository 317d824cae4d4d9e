"""What `scripts/export_policy.py` and `lfjax export` run, flags included (`main`). The script's own text:

Export a trained policy for `lfjax_runtime` (runtime/): plain numpy weights + a JSON description, and
optionally an ONNX graph of the same Q-network.

    python scripts/export_policy.py --run results/runs/pqn/seed0 --out results/exported/pqn_seed0 \
        --onnx results/exported/pqn_seed0/policy.onnx
    python scripts/export_policy.py --headline                    # every headline policy → results/exported/
    python scripts/export_policy.py --index results/exported      # rewrite results/exported/index.md

OUT/weights.npz holds the arrays under stable names (`torso<i>_kernel`, `torso<i>_bias`, `torso<i>_ln_scale`,
`torso<i>_ln_bias`, then `value_hidden_*`, `value_out_*`, `adv_hidden_*`, `adv_out_*` for a dueling head or
`head_hidden_*`, `head_out_*` for a plain one; kernels [in, out]). OUT/policy.json holds the network shape,
the action table's values, frame_stack, the observation scales and the env config the observation is rebuilt
from, the source policy file with its sha256 and the lfjax git commit. The ONNX graph (opset 17: Gemm,
LayerNormalization, Relu, ReduceMean, Add, Sub) maps input "obs" [batch, 36·frame_stack] float32 to output
"q_values" [batch, 40].
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import re
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from lfjax.resources import runtime_importable

ROOT = Path(__file__).resolve().parents[2]
runtime_importable()  # installed, or the clone's runtime/

from lfjax_runtime.network import LAYER_NORM_EPSILON, expected_shapes, weight_names  # noqa: E402
from lfjax_runtime.policy import FORMAT, POLICY_JSON, WEIGHTS_FILE  # noqa: E402

ONNX_OPSET = 17  # the first opset with LayerNormalization
ONNX_IR_VERSION = 8  # the oldest IR that carries opset 17, so older onnxruntime builds load the graph


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _display(path: Path) -> str:
    """A path relative to the repository when inside it (what the JSON and README record)."""
    p = Path(path).resolve()
    return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p)


def named_weights(params: dict, num_layers: int, dueling: bool, layer_norm: bool) -> dict[str, np.ndarray]:
    """flax QNetwork params → the runtime's names. Flax numbers the Dense layers in construction order: the
    torso's `num_layers`, then per head branch the outer Dense (built first in `Dense(out)(relu(Dense(h)(x)))`)
    before the inner one."""
    p = params["params"] if "params" in params else params
    arr = lambda module, leaf: np.asarray(p[module][leaf], np.float32)  # noqa: E731
    out: dict[str, np.ndarray] = {}
    for i in range(num_layers):
        out[f"torso{i}_kernel"], out[f"torso{i}_bias"] = arr(f"Dense_{i}", "kernel"), arr(f"Dense_{i}", "bias")
        if layer_norm:
            out[f"torso{i}_ln_scale"], out[f"torso{i}_ln_bias"] = arr(f"LayerNorm_{i}", "scale"), arr(f"LayerNorm_{i}", "bias")
    branches = ("value", "adv") if dueling else ("head",)
    for j, branch in enumerate(branches):
        outer, inner = f"Dense_{num_layers + 2 * j}", f"Dense_{num_layers + 2 * j + 1}"
        out[f"{branch}_out_kernel"], out[f"{branch}_out_bias"] = arr(outer, "kernel"), arr(outer, "bias")
        out[f"{branch}_hidden_kernel"], out[f"{branch}_hidden_bias"] = arr(inner, "kernel"), arr(inner, "bias")
    return out


def dumps(obj: Any) -> str:
    """JSON with one key per line but every innermost list of numbers on one line."""
    text = json.dumps(obj, indent=1)
    return re.sub(r"\[\s*([^\[\]{}\"]*?)\s*\]", lambda m: "[" + " ".join(m.group(1).split()) + "]", text) + "\n"


def write_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """np.savez, but byte-identical for identical arrays: fixed timestamps and order, stored uncompressed (a
    deflate stream can differ between zlib builds; float weights barely compress anyway)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as z:
        for name in sorted(arrays):
            member = io.BytesIO()
            np.lib.format.write_array(member, np.ascontiguousarray(arrays[name]), allow_pickle=False)
            z.writestr(zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0)), member.getvalue())
    path.write_bytes(buf.getvalue())


def onnx_model(weights: dict[str, np.ndarray], shape: dict) -> Any:
    """The Q-network as an ONNX ModelProto: "obs" [batch, input_dim] → "q_values" [batch, num_actions]."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    inits = [numpy_helper.from_array(weights[name], name) for name in weight_names(
        shape["num_layers"], shape["dueling"], shape["layer_norm"])]
    nodes = []
    x = "obs"
    for i in range(shape["num_layers"]):
        nodes.append(helper.make_node("Gemm", [x, f"torso{i}_kernel", f"torso{i}_bias"], [f"torso{i}_dense"]))
        x = f"torso{i}_dense"
        if shape["layer_norm"]:
            nodes.append(helper.make_node("LayerNormalization", [x, f"torso{i}_ln_scale", f"torso{i}_ln_bias"],
                                          [f"torso{i}_ln"], axis=-1, epsilon=LAYER_NORM_EPSILON))
            x = f"torso{i}_ln"
        nodes.append(helper.make_node("Relu", [x], [f"torso{i}_relu"]))
        x = f"torso{i}_relu"

    def branch(name: str, out: str) -> None:
        nodes.append(helper.make_node("Gemm", [x, f"{name}_hidden_kernel", f"{name}_hidden_bias"], [f"{name}_hidden"]))
        nodes.append(helper.make_node("Relu", [f"{name}_hidden"], [f"{name}_relu"]))
        nodes.append(helper.make_node("Gemm", [f"{name}_relu", f"{name}_out_kernel", f"{name}_out_bias"], [out]))

    if shape["dueling"]:
        branch("value", "value")  # [batch, 1]
        branch("adv", "adv")  # [batch, A]
        nodes.append(helper.make_node("ReduceMean", ["adv"], ["adv_mean"], axes=[1], keepdims=1))  # [batch, 1]
        nodes.append(helper.make_node("Add", ["value", "adv"], ["value_plus_adv"]))  # flax's order: (V + A) − mean A
        nodes.append(helper.make_node("Sub", ["value_plus_adv", "adv_mean"], ["q_values"]))  # eq. 3
    else:
        branch("head", "q_values")
    graph = helper.make_graph(
        nodes, "lfjax_q_network",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", shape["input_dim"]])],
        [helper.make_tensor_value_info("q_values", TensorProto.FLOAT, ["batch", shape["num_actions"]])],
        inits,
    )
    model = helper.make_model(graph, producer_name="lfjax scripts/export_policy.py",
                              opset_imports=[helper.make_opsetid("", ONNX_OPSET)])
    model.ir_version = ONNX_IR_VERSION
    onnx.checker.check_model(model, full_check=True)
    return model


def export(run: Path, out: Path, onnx_path: Path | None = None, command: str | None = None) -> dict:
    """Write OUT/weights.npz, OUT/policy.json (and the ONNX file) for the policy at `run` → the JSON written."""
    from flax import serialization

    from lfjax.config import to_dict
    from lfjax.env.actions import action_table
    from lfjax.env.lidar import beam_offsets
    from lfjax.env.observation import OMEGA_SCALE, V_SCALE  # what observe divides the previous command by
    from lfjax.policy import POLICY_FILE, load_policy
    from lfjax.provenance import git_commit, package_dirty

    src = run / POLICY_FILE if run.is_dir() else run
    policy = load_policy(src)  # validates the file
    raw = serialization.msgpack_restore(src.read_bytes())
    source_meta = json.loads(raw["meta"])
    net, env = policy.network, policy.env_config
    shape = {"input_dim": policy.frame_stack * env.obs_dim, "num_actions": net.num_actions, "hidden": net.hidden,
             "num_layers": net.num_layers, "head_hidden": net.head_hidden, "dueling": net.dueling,
             "layer_norm": net.layer_norm, "layer_norm_epsilon": LAYER_NORM_EPSILON}
    weights = named_weights(raw["params"], net.num_layers, net.dueling, net.layer_norm)
    want = expected_shapes(shape)
    for name, s in want.items():
        if weights[name].shape != s:
            raise ValueError(f"{name} has shape {weights[name].shape}, expected {s}: not the QNetwork layout")
    out.mkdir(parents=True, exist_ok=True)
    write_npz(out / WEIGHTS_FILE, weights)
    meta: dict[str, Any] = {
        "format": FORMAT,
        "network": {**shape, "weights": {k: list(v) for k, v in want.items()}},
        "frame_stack": policy.frame_stack,
        "frame_dim": env.obs_dim,
        "actions": {"table": env.action_table, "values": np.asarray(action_table(env.action_table)).tolist()},
        "observation": {
            "num_beams": env.num_beams, "fov": env.fov, "max_range": env.max_range,
            "beam_angles": np.asarray(beam_offsets(env.num_beams, env.fov)).tolist(),
            "obs_pos_scale": env.obs_pos_scale, "obs_dlf_scale": env.obs_dlf_scale,
            "v_prev_scale": V_SCALE, "omega_prev_scale": OMEGA_SCALE, "target_mode": env.target_mode,
            "velocity": env.velocity_obs,
            "frame_layout": list(env.obs_layout.frame_names),  # the env's own table (lfjax.env.observation)
        },
        "env": to_dict(env),
        "weights_file": WEIGHTS_FILE,
        "weights_sha256": sha256(out / WEIGHTS_FILE),
        "source": {"policy_file": _display(src), "sha256": sha256(src),
                   **{k: source_meta[k] for k in ("variant", "seed", "episodes") if k in source_meta}},
        "lfjax_git_commit": git_commit(),
        "lfjax_package_dirty": package_dirty(),
        "command": command,
    }
    if onnx_path is not None:
        onnx_path.parent.mkdir(parents=True, exist_ok=True)
        onnx_path.write_bytes(onnx_model(weights, shape).SerializeToString())
        inside = onnx_path.resolve().parent == out.resolve()
        meta["onnx"] = {"file": onnx_path.name if inside else str(onnx_path.resolve()), "opset": ONNX_OPSET,
                        "sha256": sha256(onnx_path)}
    (out / POLICY_JSON).write_text(dumps(meta))
    return meta


# The committed policies a robot builder starts from: exported folder → source seed folder.
HEADLINE = {**{f"pqn_seed{k}": f"results/runs/pqn/seed{k}" for k in range(5)},
            **{f"robust_lr_val_seed{k}": f"results/runs/robust_lr_val/seed{k}" for k in range(3)},
            **{f"pqn_dynamics_seed{k}": f"results/runs/pqn_dynamics/seed{k}" for k in range(3)}}


def export_headline(folder: Path, with_onnx: bool) -> None:
    """Export every HEADLINE policy into FOLDER/<name>/ (with ONNX when onnx is installed), then its index."""
    for name, src in HEADLINE.items():
        out = folder / name
        command = f"python scripts/export_policy.py --headline (the {name} entry)"
        meta = export(ROOT / src, out, out / "policy.onnx" if with_onnx else None, command)
        print(f"wrote {out} ({meta['source']['policy_file']}, sha256 {meta['source']['sha256'][:16]}…)")
    print(f"wrote {write_index(folder)}")


def write_index(folder: Path) -> Path:
    """FOLDER/index.md: one table row per exported policy in FOLDER/*/policy.json."""
    rows = []
    for p in sorted(folder.glob(f"*/{POLICY_JSON}")):
        m = json.loads(p.read_text())
        onnx = (m.get("onnx") or {}).get("file", "–")
        rows.append(f"| `{p.parent.name}` | `{m['source']['policy_file']}` | `{m['source']['sha256'][:16]}…` | "
                    f"`{onnx}` | `{m['lfjax_git_commit'][:10]}` | `{m['command']}` |")
    text = "\n".join([
        "# Exported policies",
        "",
        "The headline policies exported for `lfjax_runtime` (`runtime/`, numpy only, no JAX): each folder",
        "holds `weights.npz`, `policy.json` (network shape, action table, frame stack, observation scales, env",
        "config, source file and its sha256, lfjax commit) and `policy.onnx` (opset 17). Load one with",
        "`lfjax_runtime.LeaderPolicy.load(folder)`; `runtime/README.md` says how, and what parity was measured.",
        "Written by `python scripts/export_policy.py --headline` (this table alone: `--index FOLDER`).",
        "",
        "| folder | source policy | source sha256 | onnx | lfjax commit | command |",
        "|---|---|---|---|---|---|",
        *rows,
        "",
    ])
    (folder / "index.md").write_text(text)
    return folder / "index.md"


def main(argv: list[str] | None = None, prog: str = "lfjax export") -> int:
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n", 1)[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--policy", "--run", dest="run",
                      help="a run's seed directory (seed<k>/policy.msgpack) or a policy .msgpack file")
    mode.add_argument("--index", help="a folder of exported policies: (re)write its index.md table")
    mode.add_argument("--headline", action="store_true", help="export every headline policy into results/exported/")
    ap.add_argument("--out", help="output folder (weights.npz, policy.json)")
    ap.add_argument("--onnx", default=None, help="also write the ONNX graph here (e.g. OUT/policy.onnx)")
    args = ap.parse_args(argv)
    if args.index:
        print(f"wrote {write_index(Path(args.index))}")
        return 0
    if args.headline:
        try:
            import onnx  # noqa: F401
            with_onnx = True
        except ImportError:
            with_onnx = False
        export_headline(Path(args.out) if args.out else ROOT / "results" / "exported", with_onnx)
        return 0
    run = Path(args.run)
    if not args.out:
        print("error: --out is required with --run", file=sys.stderr)
        return 2
    if not (run.is_file() or (run / "policy.msgpack").is_file()):
        print(f"error: --run {str(run)!r} holds no policy.msgpack", file=sys.stderr)
        return 2
    command = "python scripts/export_policy.py " + " ".join(argv if argv is not None else sys.argv[1:])
    if args.onnx:
        try:
            import onnx  # noqa: F401
        except ImportError:
            print("error: --onnx needs the onnx package (pip install -c constraints.txt onnx)", file=sys.stderr)
            return 2
    try:
        meta = export(run, Path(args.out), Path(args.onnx) if args.onnx else None, command)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {args.out} ({meta['source']['policy_file']}, sha256 {meta['source']['sha256'][:16]}…"
          + (f", {args.onnx}" if args.onnx else "") + ")")
    return 0

