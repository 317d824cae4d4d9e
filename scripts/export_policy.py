#!/usr/bin/env python
"""Export a trained policy for `lfjax_runtime` (runtime/): plain numpy weights + a JSON description, and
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
import sys
from pathlib import Path

from lfjax.tools.export_policy import HEADLINE, ROOT, export, export_headline, sha256, write_index  # noqa: F401 (tests read HEADLINE, sha256 here)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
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


if __name__ == "__main__":
    sys.exit(main())
