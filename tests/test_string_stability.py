"""String stability in the frequency domain (world.md §17, `lfjax.evaluation.string_stability`)."""

from __future__ import annotations

import numpy as np

from lfjax.env.config import EnvConfig
from lfjax.evaluation.string_stability import FLOOR, Excitation, amplitudes, link_gains, spacing_amplitudes, tail_ratio

SHORT = Excitation(warmup_s=30.0, periods=2)


def test_the_one_bin_transform_reads_a_sinusoid_s_amplitude():
    dt, omegas = 0.1, np.array([0.2, 1.0])
    t = np.arange(2000) * dt
    spacing = np.stack([np.stack([0.9 + 0.2 * np.sin(w * t + 0.3), 0.9 + 0.05 * np.sin(w * t)], -1) for w in omegas])
    amp = amplitudes(spacing, omegas, start=300, dt=dt)  # [F, N]
    assert np.allclose(amp, [[0.2, 0.05], [0.2, 0.05]], rtol=0.02)
    assert np.allclose(link_gains(amp), 0.25, rtol=0.03)


def test_a_link_that_passes_no_error_on_has_gain_zero():
    amp = np.array([[0.1, 1e-5, 2e-3]])  # follower 2 and 3: below a centimetre
    assert np.array_equal(link_gains(amp), [[0.0, 0.0]])
    assert np.isclose(link_gains(np.array([[1e-5, 0.05]]))[0, 0], 0.05 / FLOOR)
    assert np.isclose(tail_ratio(np.array([[0.1, 0.05, 0.2], [0.2, 0.01, 0.1]])), 1.0)


def test_the_paper_s_chain_passes_the_leader_s_wave_on_and_the_leader_topology_does_not():
    """Predecessor following: every follower's spacing swings with the leader's speed, by no more than the
    one ahead of it; on the leader's path (a straight line here) followers 2.. keep their spacing."""
    freqs = np.array([0.1, 0.5])
    chain = spacing_amplitudes(EnvConfig(num_followers=3, follower_topology="predecessor", follower_law="pd"), freqs,
                               SHORT)
    assert (chain > 0.02).all() and link_gains(chain).max() <= 1.0
    path = spacing_amplitudes(EnvConfig(num_followers=3, follower_topology="leader", follower_law="pd"), freqs, SHORT)
    assert (path[:, 0] > 0.02).all() and (path[:, 1:] < FLOOR).all()
