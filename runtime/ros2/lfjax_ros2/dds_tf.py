"""The part of tf2_ros the nodes use, on the DDS layer (`lfjax_ros2.dds`): a buffer fed by `/tf` and `/tf_static`
that composes chains of frames, and the listener that feeds it."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from lfjax_ros2 import dds_msgs as msgs
from lfjax_ros2.dds_qos import TF_QOS, TF_STATIC_QOS


class TransformException(Exception):
    pass


class LookupException(TransformException):
    pass


def _matrix(t: Any) -> np.ndarray:
    """A geometry_msgs/Transform → its 4×4 homogeneous matrix."""
    q = t.rotation
    x, y, z, w = (float(q.x), float(q.y), float(q.z), float(q.w))
    m = np.eye(4)
    m[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    m[:3, 3] = [float(t.translation.x), float(t.translation.y), float(t.translation.z)]
    return m


def _transform(m: np.ndarray) -> msgs.Transform:
    """A 4×4 rigid matrix → geometry_msgs/Transform (Shepperd's quaternion extraction)."""
    r = m[:3, :3]
    tr = np.trace(r)
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        w, x, y, z = 0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + r[i, i] - r[j, j] - r[k, k], 1e-12))
        q = [0.0, 0.0, 0.0]
        q[i] = 0.25 * s
        q[j] = (r[j, i] + r[i, j]) / s
        q[k] = (r[k, i] + r[i, k]) / s
        w = (r[k, j] - r[j, k]) / s
        x, y, z = q
    return msgs.Transform(msgs.Vector3(*map(float, m[:3, 3])), msgs.Quaternion(float(x), float(y), float(z), float(w)))


class Buffer:
    """tf2_ros.Buffer: the newest transform of every child frame (from `/tf`, or `/tf_static`), and lookups along
    the tree through the frames' nearest common ancestor. The stamp of a chained lookup is the oldest stamp of
    its non-static links (0 when every link is static)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.links: dict[str, tuple[Any, bool]] = {}  # child → (TransformStamped, static)

    def set_transform(self, transform: Any, authority: str = "", static: bool = False) -> None:
        self.links[str(transform.child_frame_id).lstrip("/")] = (transform, static)

    def _chain(self, frame: str) -> list[str]:
        chain = [frame]
        while chain[-1] in self.links and len(chain) < 1000:
            chain.append(str(self.links[chain[-1]][0].header.frame_id).lstrip("/"))
        return chain

    def _to_ancestor(self, chain: list[str], ancestor: str) -> tuple[np.ndarray, list[Any]]:
        m, stamps = np.eye(4), []
        for frame in chain[: chain.index(ancestor)]:
            t, static = self.links[frame]
            m = _matrix(t.transform) @ m
            if not static:
                stamps.append(t.header.stamp)
        return m, stamps

    def lookup_transform(self, target: str, source: str, time: Any = None, *args: Any, **kwargs: Any) -> Any:
        target, source = target.lstrip("/"), source.lstrip("/")
        up_source, up_target = self._chain(source), self._chain(target)
        common = next((f for f in up_source if f in up_target), None)
        if common is None:
            known = source in self.links or any(str(t.header.frame_id).lstrip("/") == source
                                                for t, _ in self.links.values())
            what = "are not connected" if known else f'"{source}" does not exist'
            raise LookupException(f'lookup {target!r} <- {source!r}: the frames {what}')
        m_source, s_stamps = self._to_ancestor(up_source, common)
        m_target, t_stamps = self._to_ancestor(up_target, common)
        stamps = s_stamps + t_stamps
        oldest = min(stamps, key=lambda s: (s.sec, s.nanosec)) if stamps else msgs.Time()
        out = msgs.TransformStamped(msgs.Header(msgs.Time(oldest.sec, oldest.nanosec), target), source)
        out.transform = _transform(np.linalg.inv(m_target) @ m_source)
        return out


class TransformListener:
    """tf2_ros.TransformListener: fills `buffer` from `/tf` (reliable, depth 100) and `/tf_static`
    (transient-local: the static frames published before this node started arrive too)."""

    def __init__(self, buffer: Buffer, node: Any, *args: Any, **kwargs: Any) -> None:
        def take(message: Any, static: bool) -> None:
            for t in message.transforms:
                buffer.set_transform(t, static=static)

        node.create_subscription(msgs.TFMessage, "/tf", lambda m: take(m, False), TF_QOS)
        node.create_subscription(msgs.TFMessage, "/tf_static", lambda m: take(m, True), TF_STATIC_QOS)
