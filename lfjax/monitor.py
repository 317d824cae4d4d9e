"""Watching a run: each seed's per-chunk metrics read back from its log, and an optional TensorBoard writer.

The log (`seed<k>/log.jsonl`, one JSON object per chunk, appended as the run trains; compressed to
`log.jsonl.gz` once the run finishes, byte-reproducibly) is the record; TensorBoard (`--tensorboard`, the
`tensorboard` extra: tensorboardX) mirrors its scalar metrics under `seed<k>/tensorboard/`, at the seed's
env-step count, for `tensorboard --logdir RUN_DIR`.
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path

LOG_FILE = "log.jsonl"


PACKED_LOG_FILE = LOG_FILE + ".gz"


def log_file(seed_dir: str | Path) -> Path | None:
    """The seed's log: `log.jsonl` while it trains, `log.jsonl.gz` once finished; None if neither exists."""
    seed_dir = Path(seed_dir)
    for name in (LOG_FILE, PACKED_LOG_FILE):
        if (seed_dir / name).is_file():
            return seed_dir / name
    return None


def read_log_text(seed_dir: str | Path) -> str:
    """The log's text, one JSON object per line, from either file."""
    path = log_file(seed_dir)
    if path is None:
        raise ValueError(f"{str(seed_dir)!r} holds no {LOG_FILE} (nor {PACKED_LOG_FILE})")
    return gzip.decompress(path.read_bytes()).decode() if path.suffix == ".gz" else path.read_text()


def read_log(seed_dir: str | Path) -> list[dict]:
    """A seed's chunk rows, oldest first, from `log.jsonl` or a compressed `log.jsonl.gz`."""
    return [json.loads(line) for line in read_log_text(seed_dir).splitlines() if line.strip()]


def pack_log(seed_dir: str | Path) -> None:
    """`log.jsonl` → `log.jsonl.gz` (no timestamp in the header: the same log gives the same bytes)."""
    plain = Path(seed_dir) / LOG_FILE
    if plain.is_file():
        (Path(seed_dir) / PACKED_LOG_FILE).write_bytes(gzip.compress(plain.read_bytes(), compresslevel=9, mtime=0))
        plain.unlink()


def unpack_log(seed_dir: str | Path) -> None:
    """`log.jsonl.gz` → `log.jsonl`, so a resumed run appends to it."""
    packed = Path(seed_dir) / PACKED_LOG_FILE
    if packed.is_file():
        (Path(seed_dir) / LOG_FILE).write_bytes(gzip.decompress(packed.read_bytes()))
        packed.unlink()


class TensorBoardWriter:
    """One tensorboardX writer per member folder (`seed<k>`); `write(folder, row)` adds every scalar of a log row."""

    def __init__(self, out_dir: Path, folders: list[str]) -> None:
        try:
            from tensorboardX import SummaryWriter
        except ImportError:
            raise ValueError("--tensorboard needs tensorboardX: pip install -e '.[tensorboard]'") from None
        self.writers = {f: SummaryWriter(str(out_dir / f / "tensorboard")) for f in folders}

    def write(self, folder: str, row: dict) -> None:
        step = int(row.get("env_steps", row.get("chunk", 0)))
        w = self.writers[folder]
        for k, v in row.items():
            if isinstance(v, (int, float)) and not isinstance(v, bool) and k not in ("chunk", "env_steps"):
                w.add_scalar(k, v, step)
        w.flush()

    def close(self) -> None:
        for w in self.writers.values():
            w.close()


__all__ = ["LOG_FILE", "PACKED_LOG_FILE", "TensorBoardWriter", "log_file", "pack_log", "read_log", "read_log_text",
           "unpack_log"]
