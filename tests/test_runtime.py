"""lfjax_runtime (runtime/): the exported policy acts like lfjax's without JAX.

Parity on observations recorded from greedy lfjax episodes of a committed policy (Hard and fresh geometries),
for numpy and onnxruntime; a whole episode driven through `LeaderPolicy.act` from simulator poses and a
synthetic LaserScan takes lfjax's actions; the package installs and runs in a fresh venv without JAX; the
ROS 2 node's message handling works on plain stand-in objects.
"""

import functools
import importlib.util
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import lfjax
from lfjax.env import dynamics
from lfjax.env import geometry as geo
from lfjax.env.actions import uniform_actions
from lfjax.env.config import EnvConfig
from lfjax.env.env import LeaderFollowerEnv
from lfjax.env.lidar import lidar_scan
from lfjax.env.outcome import SUCCESS
from lfjax.env.params import EnvParams
from lfjax.env.wrappers import AutoReset, FrameStack
from lfjax.evaluation.evaluator import EVAL_KEY
from lfjax.learners.networks import QNetwork
from lfjax.policy import Policy, save_policy

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "runtime"))

from lfjax_runtime import LaserScan, LeaderPolicy, Mission, relative_pose, resample_scan  # noqa: E402
from lfjax_runtime.observation import current_target, update_passed  # noqa: E402


def _module(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod  # dataclasses look their module up here
    spec.loader.exec_module(mod)
    return mod


export_policy = _module(ROOT / "scripts" / "export_policy.py", "export_policy")
ros_node = _module(ROOT / "runtime" / "examples" / "ros2_leader_node.py", "ros2_leader_node")

SOURCE = ROOT / "results" / "runs" / "pqn" / "seed0"
RECORD_ENVS, RECORD_STEPS = 16, 320  # per geometry: 2 × 16 × 320 = 10,240 observations, episodes through the door
HAS_ONNX = importlib.util.find_spec("onnx") is not None and importlib.util.find_spec("onnxruntime") is not None
needs_onnx = pytest.mark.skipif(not HAS_ONNX, reason="onnx / onnxruntime not installed")


@pytest.fixture(scope="module")
def policy() -> Policy:
    return lfjax.load_policy(SOURCE)


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    """A fresh export of the committed pqn seed 0 (with the ONNX graph when onnx is installed)."""
    out = tmp_path_factory.mktemp("exported") / "pqn_seed0"
    args = ["--run", str(SOURCE), "--out", str(out)] + (["--onnx", str(out / "policy.onnx")] if HAS_ONNX else [])
    assert export_policy.main(args) == 0
    return out


def _recorder(policy: Policy):
    """A jitted greedy lfjax rollout (params, distribution, key) → every observation it acted on [N, 108] and
    lfjax's Q-values for it [N, 40]: RECORD_ENVS auto-resetting envs (a fresh geometry from the distribution per
    episode) for RECORD_STEPS steps."""
    env = FrameStack(AutoReset(LeaderFollowerEnv(policy.env_config)), policy.frame_stack)

    @jax.jit
    def run(params, dist, key):
        state = jax.vmap(env.reset, in_axes=(0, None))(jax.random.split(key, RECORD_ENVS), dist)

        def body(state, k):
            q = policy.network.apply(params, state.obs)  # [E, 40]
            nxt = jax.vmap(env.step, in_axes=(0, 0, 0, None))(jax.random.split(k, RECORD_ENVS), state,
                                                              jnp.argmax(q, -1), dist)
            return nxt, (state.obs, q)

        _, (obs, q) = jax.lax.scan(body, state, jax.random.split(key, RECORD_STEPS))  # [T, E, 108], [T, E, 40]
        return obs.reshape(-1, obs.shape[-1]), q.reshape(-1, q.shape[-1])

    return run


@pytest.fixture(scope="module")
def recorded(policy) -> tuple[np.ndarray, np.ndarray]:
    """10,240 observations from lfjax episodes on Hard and on fresh geometries, with lfjax's Q-values."""
    run = _recorder(policy)
    keys = jax.random.split(jax.random.PRNGKey(EVAL_KEY))
    parts = [run(policy.params, geo.as_distribution(s), k) for s, k in zip(("hard", "generalization"), keys)]
    return np.concatenate([np.asarray(p[0]) for p in parts]), np.concatenate([np.asarray(p[1]) for p in parts])


def _parity(q_ref: np.ndarray, q: np.ndarray) -> tuple[float, float]:
    return float(np.max(np.abs(q - q_ref))), float(np.mean(np.argmax(q, -1) == np.argmax(q_ref, -1)))


def test_numpy_q_values_match_lfjax_on_recorded_episodes(recorded, exported):
    obs, q_ref = recorded
    assert obs.shape == (10_240, 108) and obs.dtype == np.float32
    assert np.unique(obs[:, 8:10], axis=0).shape[0] >= 3  # the episodes reach past the gap and the door
    max_dq, agree = _parity(q_ref, LeaderPolicy.load(exported).q_values(obs))
    print(f"numpy: N={obs.shape[0]} max|dQ|={max_dq:.2e} greedy agreement={agree:.5f}")
    assert max_dq < 1e-4 and agree >= 0.999


@needs_onnx
def test_onnxruntime_q_values_match_lfjax_on_recorded_episodes(recorded, exported):
    import onnx

    model = onnx.load(str(exported / "policy.onnx"))
    assert [i.name for i in model.graph.input] == ["obs"] and [o.name for o in model.graph.output] == ["q_values"]
    dims = lambda v: [d.dim_param or d.dim_value for d in v.type.tensor_type.shape.dim]  # noqa: E731
    assert dims(model.graph.input[0]) == ["batch", 108] and dims(model.graph.output[0]) == ["batch", 40]
    assert {n.op_type for n in model.graph.node} >= {"Gemm", "LayerNormalization", "Relu", "ReduceMean"}
    obs, q_ref = recorded
    max_dq, agree = _parity(q_ref, LeaderPolicy.load(exported, backend="onnx").q_values(obs))
    print(f"onnxruntime: N={obs.shape[0]} max|dQ|={max_dq:.2e} greedy agreement={agree:.5f}")
    assert max_dq < 1e-4 and agree >= 0.999


def test_headline_export_is_one_command_and_deterministic(exported, tmp_path):
    """`export_policy.py --headline` writes every headline policy (the exports are regenerated, not committed),
    each recording its source file's sha256, and the same bytes as a single export of that seed."""
    folder = tmp_path / "exported"
    assert export_policy.main(["--headline", "--out", str(folder)]) == 0
    folders = sorted(p.parent.name for p in folder.glob("*/policy.json"))
    assert folders == sorted(export_policy.HEADLINE)
    for name in folders:
        m = json.loads((folder / name / "policy.json").read_text())
        assert m["source"]["sha256"] == export_policy.sha256(ROOT / m["source"]["policy_file"]), name
        assert m["weights_sha256"] == export_policy.sha256(folder / name / "weights.npz"), name
        if HAS_ONNX:
            assert m["onnx"]["sha256"] == export_policy.sha256(folder / name / "policy.onnx"), name
    assert (folder / "index.md").is_file()
    assert export_policy.main(["--run", str(tmp_path), "--out", str(tmp_path / "out")]) == 2  # no policy there
    meta = json.loads((folder / "pqn_seed0" / "policy.json").read_text())
    assert meta["source"]["policy_file"] == "results/runs/pqn/seed0/policy.msgpack"
    assert (folder / "pqn_seed0" / "weights.npz").read_bytes() == (exported / "weights.npz").read_bytes()  # deterministic
    if HAS_ONNX:
        assert (folder / "pqn_seed0" / "policy.onnx").read_bytes() == (exported / "policy.onnx").read_bytes()
    assert meta["actions"]["values"] == np.asarray(lfjax.load_policy(SOURCE).actions).tolist()


@pytest.mark.parametrize("dueling,layer_norm,num_layers", [(False, True, 2), (True, False, 1), (False, False, 0)])
def test_other_network_shapes_match(tmp_path, dueling, layer_norm, num_layers):
    """Plain head, no LayerNorm, other depth and width: numpy (and onnxruntime) still compute QNetwork."""
    net = QNetwork(hidden=24, num_layers=num_layers, head_hidden=8, dueling=dueling, layer_norm=layer_norm)
    params = net.init(jax.random.PRNGKey(num_layers), jnp.zeros((1, 36)))
    cfg = EnvConfig(action_table="uniform")
    src = save_policy(tmp_path / "seed0" / "policy.msgpack", params, net, 1, cfg)
    out = tmp_path / "out"
    args = ["--run", str(src), "--out", str(out)] + (["--onnx", str(out / "q.onnx")] if HAS_ONNX else [])
    assert export_policy.main(args) == 0
    obs = np.random.default_rng(0).uniform(-1, 1, (256, 36)).astype(np.float32)
    q_ref = np.asarray(net.apply(params, obs))
    for backend in ("numpy", "onnx") if HAS_ONNX else ("numpy",):
        rt = LeaderPolicy.load(out, backend=backend)
        assert np.max(np.abs(rt.q_values(obs) - q_ref)) < 1e-5
        assert rt.frame_stack == 1 and np.allclose(rt.actions, np.asarray(uniform_actions()))


def _synthetic_scan(pose: np.ndarray, segments: np.ndarray) -> LaserScan:
    """A 270° LaserScan, 1081 rays 0.25° apart, 10 m range, no-return rays as +inf (as a real driver sends)."""
    fov, n, rmax = 1.5 * math.pi, 1081, 10.0
    ranges = np.asarray(_scan_1081(jnp.asarray(pose[:2]), jnp.asarray(pose[2]), segments), np.float64)
    return LaserScan(np.where(ranges >= rmax, np.inf, ranges), -fov / 2, fov / (n - 1), rmax)


_scan_1081 = jax.jit(lambda p, h, s: lidar_scan(p, h, s, 1081, 1.5 * math.pi, 10.0))


def _params_of(setting: str, key: jax.Array) -> EnvParams:
    return jax.tree_util.tree_map(float, geo.as_distribution(setting).sample(key))


@functools.lru_cache(maxsize=4)
def _programs(network: QNetwork, env_config: EnvConfig, frame_stack: int):
    """Jitted (reset, step, Q) of a frame-stacked env and a network, compiled once per test session."""
    env = FrameStack(LeaderFollowerEnv(env_config), frame_stack)
    return jax.jit(env.reset), jax.jit(env.step), jax.jit(network.apply)


def _episode(policy: Policy, params: EnvParams, runtime: LeaderPolicy | None) -> dict:
    """One episode on `params`, acting with lfjax's greedy policy (`runtime=None`) or with `runtime.act` on
    the simulator's poses, a synthetic LaserScan and the follower pose relative to the leader."""
    reset, step, q_fn = _programs(policy.network, policy.env_config, policy.frame_stack)
    state = reset(jax.random.PRNGKey(0), params)
    segments = geo.wall_segments(params)
    mission = Mission.from_centres((params.gap_x, params.wall_y), (8.0, params.door_y), gap_width=params.gap_width,
                                   door_width=params.door_width)
    actions, margins, obs_gap = [], [], 0.0
    if runtime is not None:
        runtime.reset()
    while True:
        if runtime is None:
            q = np.asarray(q_fn(policy.params, state.obs[None]))[0]  # [40]
            a = int(np.argmax(q))
            top2 = np.sort(q)[-2:]
            margins.append(float(top2[1] - top2[0]))  # how near the greedy choice was to a tie
        else:
            leader, follower = np.asarray(state.inner.leader, np.float64), np.asarray(state.inner.follower[0], np.float64)
            velocity = np.asarray(state.inner.velocity[0]) if policy.env_config.velocity_obs else None  # odometry
            runtime.act(_synthetic_scan(leader, segments), leader, relative_pose(leader, follower)[:2], mission,
                        velocity=velocity)
            a = runtime.last_action
            obs_gap = max(obs_gap, float(np.max(np.abs(runtime.frames.reshape(-1) - np.asarray(state.obs)))))
        actions.append(a)
        state = step(jax.random.PRNGKey(0), state, a, params)
        if bool(state.terminated | state.truncated):
            return {"actions": actions, "outcome": int(state.info["outcome"]), "obs_gap": obs_gap, "margins": margins}


@pytest.mark.parametrize("setting", ["hard", "generalization"])
def test_runtime_drives_an_episode_like_lfjax(policy, exported, setting):
    params = _params_of(setting, jax.random.PRNGKey(3))
    ref = _episode(policy, params, None)
    got = _episode(policy, params, LeaderPolicy.load(exported))
    print(f"{setting}: {len(ref['actions'])} steps, outcome {ref['outcome']}, max |obs − lfjax obs| "
          f"{got['obs_gap']:.1e}, smallest top-2 Q margin {min(ref['margins']):.1e}")
    assert ref["outcome"] == SUCCESS
    differ = [t for t, (a, b) in enumerate(zip(got["actions"], ref["actions"])) if a != b]
    assert not differ and len(got["actions"]) == len(ref["actions"]), (
        f"first differing step {differ[:1]}, lfjax's top-2 Q margin there {[ref['margins'][t] for t in differ[:1]]}")
    assert got["outcome"] == ref["outcome"]
    # The 1081-ray scan's beams point at float32 angles ~1e-7 rad off the 21-beam scan's, which moves a grazing
    # reading by ~2e-5 m (measured: 7.7e-6 on the Hard episode, LiDAR beam 3; every other entry < 4e-7).
    assert got["obs_gap"] < 5e-5


def test_scan_resampling_reads_any_scan_as_the_trained_beams():
    beams = np.linspace(-math.pi / 3, math.pi / 3, 21)
    truth = 0.5 + np.arange(21) * 0.1  # the range each trained beam should read
    # 360° scan from −π, 1° apart, 0.3° offset from the trained angles: the nearest ray is the trained beam's
    rays = -math.pi + math.radians(0.3) + math.radians(1.0) * np.arange(360)
    ranges = np.full(360, 5.0)
    for k, b in enumerate(beams):
        ranges[np.argmin(np.abs(rays - b))] = truth[k]
    got = resample_scan(ranges, rays[0], math.radians(1.0), 20.0)
    assert np.allclose(got, np.minimum(truth, 3.0))
    # the same scan reversed (a clockwise driver: negative increment) and shifted to [0, 2π) read the same
    assert np.allclose(resample_scan(ranges[::-1], rays[-1], -math.radians(1.0), 20.0), got)
    assert np.allclose(resample_scan(np.roll(ranges, -180), rays[180], math.radians(1.0), 20.0), got)
    # no return → 3 m, too close (−inf) → 0, beyond range_max → 3 m, clipped to 3 m
    bad = np.array([np.nan, np.inf, -np.inf, 4.5, 7.0, 2.0, 1.0])
    assert resample_scan(bad, -math.pi / 3, math.pi / 9, 5.0, num_beams=7).tolist() == [3.0, 3.0, 0.0, 3.0, 3.0, 2.0, 1.0]
    # "min" takes the smallest ray of each ±3° cell
    assert resample_scan([2.0, 1.0, 2.5], -math.radians(1), math.radians(1), 5.0, num_beams=1, mode="min")[0] == 1.0
    with pytest.raises(ValueError, match=r"does not cover the trained beams at \[-60.0"):
        resample_scan(np.ones(181), -math.radians(45), math.radians(0.5), 10.0)
    with pytest.raises(ValueError, match="does not cover"):
        resample_scan(np.ones(100), -math.pi / 3, math.radians(0.5), 10.0)  # ends at −10.5°


def test_milestone_latches_and_targets():
    m = Mission.from_centres((4.0, 4.0), (8.0, 6.5))
    assert np.allclose(m.goal, (8.6, 6.5)) and m.walls.shape == (7, 4)
    passed = np.zeros(2, bool)
    for pos, want_target, want_flags in [((2.0, 1.7), (4.0, 4.0), (0, 0)), ((4.0, 4.01), (8.0, 6.5), (1, 0)),
                                         ((3.0, 3.9), (8.0, 6.5), (1, 0)),  # latched: back below the wall
                                         ((8.01, 6.5), (8.6, 6.5), (1, 1))]:
        passed = update_passed(passed, np.array(pos), m)
        target, flags = current_target(passed, m)
        assert np.allclose(target, want_target) and flags.tolist() == list(want_flags)
    assert np.allclose(current_target(np.zeros(2, bool), m, "goal")[0], (8.6, 6.5))
    two = Mission.from_waypoints([(0.0, 0.0), (1.0, 0.0)])  # no gap: its flag reads 1
    assert current_target(update_passed(np.zeros(1, bool), np.array([0.5, 0.0]), two), two)[1].tolist() == [1.0, 1.0]
    with pytest.raises(ValueError, match="needs 2 normals"):
        Mission(np.zeros((3, 2)), np.zeros((1, 2)))


def _quat(yaw: float) -> SimpleNamespace:
    return SimpleNamespace(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def test_ros_node_logic_on_stand_in_messages(exported):
    """The node's message → runtime inputs → command path, with plain objects in place of ROS messages."""
    params = {"policy_dir": str(exported), "gap_centre": [4.0, 4.0], "door_centre": [8, 6.5], "odom_origin": [2.0, 1.7, 0.0]}
    mission = ros_node.mission_from_parameters(params)
    assert np.allclose(mission.goal, (8.6, 6.5)) and mission.walls is not None
    odom = SimpleNamespace(pose=SimpleNamespace(pose=SimpleNamespace(position=SimpleNamespace(x=0.0, y=0.0, z=0.0),
                                                                     orientation=_quat(math.pi / 2))))
    leader = ros_node.pose_from_odometry(odom, params["odom_origin"])
    assert np.allclose(leader, (2.0, 1.7, math.pi / 2))
    follower = SimpleNamespace(pose=SimpleNamespace(position=SimpleNamespace(x=-0.9, y=0.0, z=0.0), orientation=_quat(0.0)))
    rel = ros_node.follower_from_pose_stamped(follower)
    assert np.allclose(rel, (-0.9, 0.0, 0.0))
    fov = math.radians(240)
    scan_msg = SimpleNamespace(ranges=[np.inf] * 481, angle_min=-fov / 2, angle_increment=fov / 480, range_max=12.0)
    policy = LeaderPolicy.load(exported)
    inputs = ros_node.LatestInputs()
    assert ros_node.control_step(policy, inputs, mission, now=10.0)[2] == "waiting for scan, odom, follower_pose"
    inputs.scan, inputs.scan_time = ros_node.scan_from_msg(scan_msg), 9.95
    inputs.leader_pose, inputs.leader_time = leader, 9.9
    inputs.follower_rel, inputs.follower_time = rel, 9.0  # stale
    assert ros_node.control_step(policy, inputs, mission, now=10.0, timeout=0.5)[2] == "waiting for follower_pose"
    inputs.follower_time = 9.97
    v, omega, status = ros_node.control_step(policy, inputs, mission, now=10.0)
    assert status == "driving" and [v, omega] in policy.actions.tolist()
    assert (v, omega) == policy.prev_command and policy.frames.shape == (3, 36)
    # the same step through the runtime by hand
    policy.reset()
    assert policy.act(LaserScan([np.inf] * 481, -fov / 2, fov / 480, 12.0), leader, rel[:2], mission) == (v, omega)
    inputs.leader_pose = np.array([8.5, 6.5, 0.0])
    assert ros_node.control_step(policy, inputs, mission, now=10.0)[:3] == (0.0, 0.0, "arrived")
    twist = SimpleNamespace(linear=SimpleNamespace(x=9, y=9, z=9), angular=SimpleNamespace(x=9, y=9, z=9))
    ros_node.fill_twist(twist, 0.3, -0.2)
    assert (twist.linear.x, twist.linear.y, twist.angular.z, twist.angular.x) == (0.3, 0.0, -0.2, 0.0)
    narrow = SimpleNamespace(ranges=[1.0] * 91, angle_min=-math.pi / 4, angle_increment=math.pi / 180, range_max=5.0)
    inputs.scan, inputs.leader_pose = ros_node.scan_from_msg(narrow), leader
    with pytest.raises(ValueError, match="does not cover"):
        ros_node.control_step(policy, inputs, mission, now=10.0)
    assert ros_node.mission_from_parameters({"waypoints": [1, 1, 2, 2, 3, 1]}).waypoints.shape == (3, 2)


def test_runtime_installs_and_runs_without_jax(tmp_path, exported, recorded):
    """pip install ./runtime into a fresh venv (no system site-packages), load the export, check Q-values."""
    obs, _ = recorded
    expected = LeaderPolicy.load(exported).q_values(obs[:64])
    np.savez(tmp_path / "expected.npz", obs=obs[:64], q=expected)
    src = shutil.copytree(ROOT / "runtime", tmp_path / "runtime", ignore=shutil.ignore_patterns("__pycache__", "build",
                                                                                                   "*.egg-info"))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    pip = subprocess.run([str(py), "-m", "pip", "install", "-q", "-c", str(ROOT / "constraints.txt"), str(src)],
                         capture_output=True, text=True, timeout=300)
    assert pip.returncode == 0, pip.stderr[-2000:]
    script = f"""
import importlib.util, sys, numpy as np
assert importlib.util.find_spec("jax") is None and importlib.util.find_spec("lfjax") is None
from lfjax_runtime import LeaderPolicy
e = np.load({str(tmp_path / "expected.npz")!r})
q = LeaderPolicy.load({str(exported)!r}).q_values(e["obs"])
assert q.shape == (64, 40) and np.max(np.abs(q - e["q"])) < 1e-6, np.max(np.abs(q - e["q"]))
try:
    import jax
except ImportError:
    print("ok: no jax")
"""
    r = subprocess.run([str(py), "-c", script], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 0 and r.stdout.strip() == "ok: no jax", r.stdout + r.stderr[-2000:]


def test_runtime_observes_the_measured_velocity_like_lfjax(tmp_path):
    """A policy trained with velocity_obs under robot dynamics: the runtime's frames, given odometry's (v, ω),
    are lfjax's, step by step (a random network: only the observation is compared); without it, a clear error."""
    cfg = EnvConfig(velocity_obs=True, dynamics=dynamics.preset("pioneer"))
    net = QNetwork(hidden=32, num_layers=1, head_hidden=16)
    params = net.init(jax.random.PRNGKey(0), jnp.zeros((1, 2 * cfg.obs_dim)))
    src = save_policy(tmp_path / "seed0" / "policy.msgpack", params, net, 2, cfg)
    assert export_policy.main(["--run", str(src), "--out", str(tmp_path / "out")]) == 0
    runtime = LeaderPolicy.load(tmp_path / "out")
    assert runtime.obs_config.velocity and runtime.obs_config.frame_dim == cfg.obs_dim == 38
    policy = lfjax.load_policy(src)
    got = _episode(policy, _params_of("generalization", jax.random.PRNGKey(5)), runtime)
    assert len(got["actions"]) > 5 and got["obs_gap"] < 5e-5
    runtime.reset()
    with pytest.raises(ValueError, match="observes the leader's velocity"):
        runtime.act(LaserScan([3.0] * 360, -math.pi, 2 * math.pi / 360, 3.0), (1.0, 1.0, 0.0), (-0.9, 0.0),
                    Mission.from_centres((4.0, 4.0), (8.0, 6.5)), follower_clearance=1.0)


def test_runtime_mirrors_the_observation_layout():
    """runtime/ is JAX-free, so it mirrors lfjax's `ObsLayout` as constants: they must agree."""
    from lfjax_runtime import observation as rt_obs

    from lfjax.env.observation import ObsLayout

    layout = ObsLayout()
    assert rt_obs.HEAD_DIM == layout.head_dim
    assert rt_obs.FRAME_LAYOUT == layout.head_names
    cfg = rt_obs.ObservationConfig()
    assert cfg.frame_dim == EnvConfig().obs_dim == layout.dim
    assert rt_obs.FRAME_LAYOUT + rt_obs.VELOCITY_LAYOUT == ObsLayout(velocity=True).head_names
    assert rt_obs.ObservationConfig(velocity=True).frame_dim == EnvConfig(velocity_obs=True).obs_dim
