"""Exact-arc unicycle integration and angle wrapping."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from lfjax.env.kinematics import unicycle_step, wrap_angle

SETTINGS = settings(max_examples=40, deadline=None)
PI32 = float(np.float32(math.pi))
step = jax.jit(unicycle_step, static_argnames=("dt",))


def pose(x, y, th):
    return jnp.asarray([x, y, th], jnp.float32)


def test_straight_line():
    np.testing.assert_allclose(np.asarray(step(pose(1.0, 2.0, 0.0), 0.5, 0.0, dt=0.1)), [1.05, 2.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(np.asarray(step(pose(0.0, 0.0, math.pi / 2), 1.0, 0.0, dt=0.1)), [0.0, 0.1, math.pi / 2],
                               atol=1e-6)


def test_turn_in_place():
    out = np.asarray(step(pose(1.0, 1.0, 0.0), 0.0, 1.0, dt=0.1))
    np.testing.assert_allclose(out, [1.0, 1.0, 0.1], atol=1e-7)


def test_quarter_circle_is_exact():
    # v = 1, ω = 1 → radius 1; a quarter turn from (0, 0) facing +x ends at (1, 1) facing +y.
    out = np.asarray(unicycle_step(pose(0.0, 0.0, 0.0), 1.0, 1.0, math.pi / 2))
    np.testing.assert_allclose(out, [1.0, 1.0, math.pi / 2], atol=1e-6)


def test_full_circle_returns_home_in_many_steps():
    p = pose(2.0, 3.0, 0.3)
    f = jax.jit(lambda p: jax.lax.fori_loop(0, 100, lambda i, q: unicycle_step(q, 0.5, 2 * math.pi / 10.0, 0.1), p))
    np.testing.assert_allclose(np.asarray(f(p)), np.asarray(p), atol=1e-4)


@SETTINGS
@given(x=st.floats(-5, 5), y=st.floats(-5, 5), th=st.floats(-math.pi, math.pi), v=st.floats(0.0, 1.0),
       w=st.floats(-2.0, 2.0), dt=st.floats(0.01, 1.0))
@example(x=0.0, y=0.0, th=2.1415926535897927, v=0.0, w=1.0, dt=1.0)  # θ + ω·dt = π: wraps to float32's −π
def test_matches_closed_form(x, y, th, v, w, dt):
    out = np.asarray(unicycle_step(pose(x, y, th), jnp.float32(v), jnp.float32(w), dt), np.float64)
    if abs(w) < 1e-3:  # reference: straight line (midpoint) for tiny ω, arc otherwise
        mid = th + w * dt / 2
        ref = [x + v * dt * math.cos(mid), y + v * dt * math.sin(mid)]
    else:
        ref = [x + v / w * (math.sin(th + w * dt) - math.sin(th)), y - v / w * (math.cos(th + w * dt) - math.cos(th))]
    np.testing.assert_allclose(out[:2], ref, atol=2e-4)
    # Heading wrapped into [−π, π), equal to θ + ω·dt modulo 2π; the bounds are float32's π (above the real π
    # by 9e-8), which a heading that lands on ±π rounds to.
    assert -PI32 <= out[2] < PI32 + 1e-6
    assert abs(math.remainder(out[2] - (th + w * dt), 2 * math.pi)) < 1e-4
    # The chord of the arc: |Δp| = 2 (v/ω) sin(ω dt / 2) (→ v·dt as ω → 0).
    chord = v * dt if abs(w) < 1e-6 else abs(2 * v / w * math.sin(w * dt / 2))
    np.testing.assert_allclose(np.hypot(out[0] - x, out[1] - y), chord, atol=2e-4)


@SETTINGS
@given(th=st.floats(-math.pi, math.pi), v=st.floats(0.0, 0.5), w=st.floats(-1.0, 1.0))
def test_substeps_compose(th, v, w):
    # The arc is exact, so ten steps of dt equal one step of 10·dt.
    p = pose(1.0, 1.0, th)
    q = p
    for _ in range(10):
        q = unicycle_step(q, jnp.float32(v), jnp.float32(w), 0.1)
    big = unicycle_step(p, jnp.float32(v), jnp.float32(w), 1.0)
    np.testing.assert_allclose(np.asarray(q[:2]), np.asarray(big[:2]), atol=1e-4)


@pytest.mark.parametrize("w", [0.0, 1e-7, 1e-5, 1e-4, 1.01e-4, 1e-3, 1e-2])
def test_small_turn_rates_are_precise(w):
    # Near ω = 0 the naive v/ω·(sin θ' − sin θ) cancels catastrophically in float32 (an error of ~1% of the
    # step at ω ≈ 1e-4); the chord form must stay at float32 rounding for every ω, the follower's included.
    for th in np.linspace(-3.0, 3.0, 13):
        out = np.asarray(step(pose(1.0, 1.0, th), jnp.float32(0.45), jnp.float32(w), dt=0.1), np.float64)
        if w == 0.0:
            ref = [1 + 0.045 * math.cos(th), 1 + 0.045 * math.sin(th)]
        else:
            ref = [1 + 0.45 / w * (math.sin(th + w * 0.1) - math.sin(th)),
                   1 - 0.45 / w * (math.cos(th + w * 0.1) - math.cos(th))]
        np.testing.assert_allclose(out[:2], ref, atol=5e-7)


def test_continuous_in_omega():
    p = pose(0.0, 0.0, 0.7)
    a = np.asarray(step(p, jnp.float32(0.5), jnp.float32(0.0), dt=0.1))
    b = np.asarray(step(p, jnp.float32(0.5), jnp.float32(1e-6), dt=0.1))
    np.testing.assert_allclose(a, b, atol=1e-6)


def test_vmap():
    poses = jnp.zeros((7, 3))
    out = jax.vmap(unicycle_step, in_axes=(0, 0, 0, None))(poses, jnp.full((7,), 0.5), jnp.linspace(-1, 1, 7), 0.1)
    assert out.shape == (7, 3)


@SETTINGS
@given(a=st.floats(-100.0, 100.0))
def test_wrap_angle(a):
    w = float(wrap_angle(jnp.float32(a)))
    assert -math.pi <= w < math.pi + 1e-5
    assert abs(math.remainder(w - a, 2 * math.pi)) < 1e-4


def test_wrap_angle_cases():
    np.testing.assert_allclose(np.asarray(wrap_angle(jnp.asarray([0.0, math.pi / 2, 3 * math.pi / 2, -3 * math.pi]))),
                               [0.0, math.pi / 2, -math.pi / 2, -math.pi], atol=1e-6)
