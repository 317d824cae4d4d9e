"""The discrete (v, ω) action tables."""

import numpy as np
import pytest

from lfjax.env import actions
from lfjax.env.actions import PHI, action_table, golden_ratio_actions, uniform_actions


@pytest.mark.parametrize("fn", [golden_ratio_actions, uniform_actions])
def test_shape_and_v_major_order(fn):
    t = np.asarray(fn())
    assert t.shape == (40, 2) and t.dtype == np.float32
    grid = t.reshape(5, 8, 2)
    # v-major: index = i_v * 8 + i_ω; v constant along a row, ω constant down a column; both ascending.
    assert np.all(grid[:, :, 0] == grid[:, :1, 0])
    assert np.all(grid[:, :, 1] == grid[:1, :, 1])
    assert np.all(np.diff(grid[:, 0, 0]) > 0)
    assert np.all(np.diff(grid[0, :, 1]) > 0)
    for i_v in range(5):
        for i_w in range(8):
            np.testing.assert_array_equal(t[i_v * 8 + i_w], grid[i_v, i_w])


@pytest.mark.parametrize("fn", [golden_ratio_actions, uniform_actions])
def test_no_zero_turn_rate(fn):
    assert np.all(np.abs(np.asarray(fn())[:, 1]) > 1e-3)  # the paper's design: no ω = 0 action


def test_golden_ratio_values():
    t = np.asarray(golden_ratio_actions()).reshape(5, 8, 2)
    np.testing.assert_allclose(t[:, 0, 0], [0.0, 0.5 * PHI**-3, 0.5 * PHI**-2, 0.5 * PHI**-1, 0.5], rtol=1e-6)
    pos = [PHI**-3, PHI**-2, PHI**-1, 1.0]
    np.testing.assert_allclose(t[0, :, 1], [-w for w in pos[::-1]] + pos, rtol=1e-6)
    np.testing.assert_allclose(PHI, (1 + 5**0.5) / 2)
    np.testing.assert_allclose(t[4, 0], [0.5, -1.0])  # index 32: top speed, hardest right turn
    np.testing.assert_allclose(np.asarray(golden_ratio_actions())[39], [0.5, 1.0])


def test_uniform_values():
    t = np.asarray(uniform_actions()).reshape(5, 8, 2)
    np.testing.assert_allclose(t[:, 0, 0], np.linspace(0, 0.5, 5), rtol=1e-6)
    np.testing.assert_allclose(t[0, :, 1], np.linspace(-1, 1, 8), rtol=1e-6)


def test_action_table_lookup():
    np.testing.assert_array_equal(np.asarray(action_table("golden_ratio")), np.asarray(golden_ratio_actions()))
    np.testing.assert_array_equal(np.asarray(action_table("uniform")), np.asarray(uniform_actions()))
    assert actions.NUM_ACTIONS == 40
    with pytest.raises(ValueError, match="action_table"):
        action_table("fibonacci")
