"""Write ROS 2 bags as MCAP files (rosbag2's default storage since Iron): messages in ROS 2's CDR encoding with
their `ros2msg` schemas, so `ros2 bag play`, Foxglove, PlotJuggler and rosbags open them.

    with BagWriter("episode.mcap") as bag:
        bag.write("/leader/cmd_vel", "geometry_msgs/msg/TwistStamped", {"header": ..., "twist": ...}, t_ns)
        bag.write_message("/leader/scan", msg, t_ns)      # any ROS message object (rclpy, DDS, stand-in)

A message is a dict of its fields or an object with them (`to_plain` turns either into dicts and lists).
Needs `mcap` and `mcap-ros2-support` (`pip install "./runtime[mcap]"`).
"""

from __future__ import annotations

import array
import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from lfjax_runtime.rosmsg import BY_CLASS_NAME, schema_text


def _writer_class() -> Any:
    try:
        from mcap_ros2.writer import Writer
    except ImportError as err:
        raise ImportError('recording ROS 2 bags needs mcap and mcap-ros2-support: pip install "./runtime[mcap]"') from err
    return Writer


def to_plain(msg: Any) -> Any:
    """A message (dataclass, rclpy message, dict) → nested dicts, lists and Python scalars."""
    if isinstance(msg, dict):
        return {k: to_plain(v) for k, v in msg.items()}
    if dataclasses.is_dataclass(msg) and not isinstance(msg, type):
        return {f.name: to_plain(getattr(msg, f.name)) for f in dataclasses.fields(msg)}
    if hasattr(msg, "get_fields_and_field_types"):  # an rclpy message
        return {name: to_plain(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple, array.array)):
        return [to_plain(v) for v in msg]
    if isinstance(msg, np.ndarray):
        return msg.tolist()
    if isinstance(msg, np.generic):
        return msg.item()
    return msg


def type_of(msg: Any) -> str:
    """The ROS 2 type name (pkg/msg/Type) of a message object, from its class name."""
    name = type(msg).__name__.rstrip("_")
    if name not in BY_CLASS_NAME:
        raise TypeError(f"cannot record a {type(msg).__name__}: no ROS 2 definition for it")
    return BY_CLASS_NAME[name]


class BagWriter:
    """One MCAP file of ROS 2 messages; schemas are registered on first use. Times are nanoseconds."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")  # noqa: SIM115 (closed by close())
        self._writer = _writer_class()(self._file)
        self._schemas: dict[str, Any] = {}
        self.counts: dict[str, int] = {}

    def write(self, topic: str, type_name: str, message: Any, t_ns: int) -> None:
        if type_name not in self._schemas:
            self._schemas[type_name] = self._writer.register_msgdef(type_name, schema_text(type_name))
        self._writer.write_message(topic, self._schemas[type_name], to_plain(message), log_time=int(t_ns),
                                   publish_time=int(t_ns), sequence=self.counts.get(topic, 0))
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def write_message(self, topic: str, msg: Any, t_ns: int) -> None:
        self.write(topic, type_of(msg), msg, t_ns)

    def metadata(self, name: str, values: dict[str, str]) -> None:
        """An MCAP metadata record (string → string): where the recording came from."""
        self._writer._writer.add_metadata(name, {str(k): str(v) for k, v in values.items()})  # the MCAP writer inside

    def close(self) -> None:
        if self._file.closed:
            return
        self._writer.finish()
        self._file.close()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
