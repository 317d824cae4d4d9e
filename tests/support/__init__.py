"""Test support: the fuzzers of the runtime's safety shield (`fuzz_shield`) and of the ROS 2 nodes (`fuzz_nodes`,
with `fuzz_nodes_inputs` and `fuzz_nodes_episode`), which `tests/test_shield.py` and `tests/test_ros2.py` run as
hypothesis properties and `scripts/fuzz_shield.py` and `scripts/fuzz_nodes.py` run at scale. Not collected by
pytest (no `test_` names). Importing any of them puts the clone's `runtime/` and `runtime/ros2/` first on
`sys.path`, so `lfjax_runtime` and `lfjax_ros2` are the checkout's."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
for _path in (ROOT / "runtime", ROOT / "runtime" / "ros2"):
    if str(_path) not in sys.path:
        sys.path.insert(0, str(_path))
