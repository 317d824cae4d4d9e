"""The validator of what every learner of a `TrainConfig` reads: each field's range, and the rules that tie
sections together (bursts need the chain compiled). A learner's own section is checked by the learner
(`DQNLearner.validate`, `PQNLearner.validate`) with the helpers here. Every error names its field (dotted
path) and the allowed range, raised before anything is compiled or written."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from lfjax.env.geometry import ChannelDistribution

if TYPE_CHECKING:
    from lfjax.config import TrainConfig


def fail(field: str, allowed: str, value: Any) -> None:
    raise ValueError(f"{field} must be {allowed}, got {value!r}")


def check_int(field: str, v: Any, lo: int) -> None:
    if not (isinstance(v, int) and not isinstance(v, bool) and v >= lo):
        fail(field, f"an int in [{lo}, inf)", v)


def check_real(field: str, v: Any, lo: float, hi: float, lo_open: bool, hi_open: bool) -> None:
    ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    ok = ok and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        fail(field, f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}", v)


def validate(cfg: TrainConfig) -> None:
    """The fields every learner reads: the run, the envs, the network, the channel. Each learner checks its own
    section (`validate` on its class in `lfjax.learners`); `TrainConfig` runs both."""
    a = cfg.agent
    check_int("num_envs", cfg.num_envs, 1)
    check_int("frame_stack", cfg.frame_stack, 1)
    check_int("run.chunk_steps", cfg.run.chunk_steps, 1)
    check_int("run.checkpoint_every", cfg.run.checkpoint_every, 1)
    check_int("run.snapshot_every", cfg.run.snapshot_every, 0)
    check_int("run.success_window", cfg.run.success_window, 1)
    check_int("run.validate_every", cfg.run.validate_every, 0)
    check_int("run.validate_episodes", cfg.run.validate_episodes, 1)
    check_real("run.validate_min_success", cfg.run.validate_min_success, 0, 1, False, False)
    check_real("run.stop_success", cfg.run.stop_success, 0.99, 1, False, False)
    check_int("run.confirm_episodes", cfg.run.confirm_episodes, 0)
    if not isinstance(cfg.run.stop_when_solved, bool):
        fail("run.stop_when_solved", "a bool", cfg.run.stop_when_solved)
    if cfg.run.stop_when_solved and not cfg.run.validate_every:
        fail("run.stop_when_solved", "false while run.validate_every = 0 (it stops on a validation)", True)
    check_int("agent.hidden", a.hidden, 1)
    check_int("agent.num_layers", a.num_layers, 0)
    check_int("agent.head_hidden", a.head_hidden, 1)
    check_real("agent.gamma", a.gamma, 0, 1, False, False)
    _validate_channel(cfg)
    for name in ("name", "label", "group"):
        if not isinstance(getattr(cfg.run, name), str):
            fail(f"run.{name}", "a str", getattr(cfg.run, name))


def _validate_channel(cfg: TrainConfig) -> None:
    c = cfg.channel
    if not isinstance(c.randomise, bool):
        fail("channel.randomise", "a bool", c.randomise)
    try:  # the ranges are checked even when off, so a config never carries an invalid one
        ChannelDistribution.make(tuple(c.delay_min), tuple(c.delay_max), tuple(c.packet_loss), cfg.env.tau_delay,
                                 tuple(c.burst_length), tuple(c.platoon_size))
    except (ValueError, TypeError) as err:
        raise ValueError(f"channel: {err}") from None
    if tuple(c.burst_length) != (0, 0) and not cfg.env.bursts:
        fail("channel.burst_length", "(0, 0) unless env.bursts is true (the burst chain is compiled only then)",
              c.burst_length)
    if tuple(c.platoon_size) != (0, 0) and not (cfg.env.variable_platoon and c.platoon_size[1] <= cfg.env.num_followers):
        fail("channel.platoon_size", f"(0, 0) unless env.variable_platoon is true, and within [1, env.num_followers = "
              f"{cfg.env.num_followers}]", c.platoon_size)
