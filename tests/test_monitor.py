"""Watching a run: logs packed once a run finishes and read either way, and the TensorBoard mirror."""

import json

import pytest

from lfjax.monitor import PACKED_LOG_FILE, TensorBoardWriter, log_file, pack_log, read_log, unpack_log

ROWS = [{"chunk": 1, "env_steps": 100, "success_window": 0.5}, {"chunk": 2, "env_steps": 200, "success_window": 0.75}]


def _write(seed_dir):
    seed_dir.mkdir(parents=True, exist_ok=True)
    (seed_dir / "log.jsonl").write_text("".join(json.dumps(r) + "\n" for r in ROWS))


def test_packed_log_reads_the_same_and_is_reproducible(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    _write(a)
    _write(b)
    assert read_log(a) == ROWS
    pack_log(a)
    pack_log(b)
    assert log_file(a) == a / PACKED_LOG_FILE and not (a / "log.jsonl").exists()
    assert read_log(a) == ROWS
    packed = (a / PACKED_LOG_FILE).read_bytes()
    assert packed == (b / PACKED_LOG_FILE).read_bytes() and packed[4:8] == bytes(4)  # the gzip header's mtime is 0
    unpack_log(a)
    assert (a / "log.jsonl").is_file() and read_log(a) == ROWS
    with pytest.raises(ValueError, match="holds no log.jsonl"):
        read_log(tmp_path / "none")


def test_tensorboard_writer_writes_scalars(tmp_path):
    pytest.importorskip("tensorboardX")
    board = TensorBoardWriter(tmp_path, ["seed0"])
    for r in ROWS:
        board.write("seed0", r)
    board.close()
    events = list((tmp_path / "seed0" / "tensorboard").glob("events.out.tfevents.*"))
    assert events and events[0].stat().st_size > 0
