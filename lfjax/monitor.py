"""Watching a run: each seed's per-chunk metrics read back from its log, and an optional TensorBoard writer.

The log (`seed<k>/log.jsonl`, one JSON object per chunk) is the record; TensorBoard (`--tensorboard`, the
`tensorboard` extra: tensorboardX) mirrors its scalar metrics under `seed<k>/tensorboard/`, at the seed's
env-step count, for `tensorboard --logdir RUN_DIR`.
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path

LOG_FILE = "log.jsonl"


def read_log(seed_dir: str | Path) -> list[dict]:
    """A seed's chunk rows, oldest first, from `log.jsonl` or a compressed `log.jsonl.gz`."""
    seed_dir = Path(seed_dir)
    plain, packed = seed_dir / LOG_FILE, seed_dir / (LOG_FILE + ".gz")
    if plain.is_file():
        text = plain.read_text()
    elif packed.is_file():
        text = gzip.decompress(packed.read_bytes()).decode()
    else:
        raise ValueError(f"{str(seed_dir)!r} holds no {LOG_FILE} (nor {LOG_FILE}.gz)")
    return [json.loads(line) for line in text.splitlines() if line.strip()]


class TensorBoardWriter:
    """One tensorboardX writer per seed; `write(seed, row)` adds every scalar of a log row."""

    def __init__(self, out_dir: Path, seeds: list[int]) -> None:
        try:
            from tensorboardX import SummaryWriter
        except ImportError:
            raise ValueError("--tensorboard needs tensorboardX: pip install -e '.[tensorboard]'") from None
        self.writers = {s: SummaryWriter(str(out_dir / f"seed{s}" / "tensorboard")) for s in seeds}

    def write(self, seed: int, row: dict) -> None:
        step = int(row.get("env_steps", row.get("chunk", 0)))
        w = self.writers[seed]
        for k, v in row.items():
            if isinstance(v, (int, float)) and not isinstance(v, bool) and k not in ("chunk", "env_steps"):
                w.add_scalar(k, v, step)
        w.flush()

    def close(self) -> None:
        for w in self.writers.values():
            w.close()


__all__ = ["LOG_FILE", "TensorBoardWriter", "read_log"]
