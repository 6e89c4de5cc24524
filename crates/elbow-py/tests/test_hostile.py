"""The hostile user's Python cases (issue 18, items 19-26): threads, fork, Ctrl-C inside a
controller, runaway allocations, diverging envs, pickling, and inputs that were converted or
refused for the wrong reason. Each test reproduces the case as it was reported; none may end
in a PanicException (a BaseException), a hang or a dead interpreter.
"""

from __future__ import annotations

import copy
import multiprocessing
import pickle
import subprocess
import sys
import threading
import tomllib
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import elbow
import elbow.envs  # noqa: F401  (registers the ids)
from elbow.envs.acrobot import AcrobotVectorEnv
from elbow.envs.arm_tasks import ReachVectorEnv, WallPushVectorEnv

ROOT = Path(__file__).resolve().parents[3]
PASSIVE = ROOT / "scenarios" / "passive-swing.toml"
ARM = elbow.Arm.preset("default")


def _threads(work, n=2):
    """Run `work()` on `n` threads started together; every exception they raised."""
    caught: list[BaseException] = []
    start = threading.Barrier(n)

    def run():
        start.wait()
        try:
            work()
        except BaseException as e:  # noqa: BLE001 (a PanicException is what we look for)
            caught.append(e)

    ts = [threading.Thread(target=run) for _ in range(n)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    return caught


def _only_clear_runtime_errors(caught):
    for e in caught:
        assert isinstance(e, RuntimeError), repr(e)  # a PanicException is not an Exception
        assert "another thread" in str(e) or "borrowed" in str(e), str(e)


# --- item 25: thread misuse ------------------------------------------------------------

@pytest.mark.parametrize("make", [
    lambda: AcrobotVectorEnv(num_envs=4096),
    lambda: ReachVectorEnv(num_envs=2048),
], ids=["acrobot", "reach"])
def test_vector_env_stepped_from_two_threads_raises_runtime_error(make):
    env = make()
    env.reset(seed=0)
    actions = env.action_space.sample() * 0

    def work():
        for _ in range(200):
            env.step(actions)

    _only_clear_runtime_errors(_threads(work))
    # The env still works from one thread afterwards.
    obs, *_ = env.step(actions)
    assert np.isfinite(obs).all()


def test_reading_an_env_state_while_another_thread_steps_it():
    env = AcrobotVectorEnv(num_envs=4096)
    env.reset(seed=0)
    q = env.state  # a view of the array the step writes
    stop = threading.Event()
    caught: list[BaseException] = []

    def stepper():
        while not stop.is_set():
            try:
                env.step(np.zeros(4096, dtype=np.int64))
            except BaseException as e:  # noqa: BLE001 (the reader may hold the state)
                caught.append(e)

    t = threading.Thread(target=stepper)
    t.start()
    try:
        for _ in range(300):
            try:
                elbow.mass_matrix(ARM, q[:, :2])
            except BaseException as e:  # noqa: BLE001
                caught.append(e)
    finally:
        stop.set()
        t.join()
    _only_clear_runtime_errors(caught)


def test_simulation_used_off_its_creating_thread():
    sim = elbow.Simulation(PASSIVE)
    here = elbow.Simulation(PASSIVE)
    got = {}

    def elsewhere():
        got["status"] = sim.run_until(0.5)
        got["time"] = sim.time
        got["state"] = sim.state
        got["summary"] = sim.summary()["steps"]

    t = threading.Thread(target=elsewhere)
    t.start()
    t.join()
    assert here.run_until(0.5) is None and got["status"] is None
    assert got["time"] == here.time
    np.testing.assert_array_equal(got["state"][0], here.state[0])
    assert got["summary"] == here.summary()["steps"]


def test_simulation_run_from_two_threads_at_once():
    sim = elbow.Simulation(PASSIVE, controller=lambda t, q, qd: (0.0, 0.0))
    ends = iter([0.3, 0.6])
    lock = threading.Lock()

    def work():
        with lock:
            t_end = next(ends)
        sim.run_until(t_end)

    _only_clear_runtime_errors(_threads(work))
    assert sim.time >= 0.3 - 1e-9


# --- item 22: KeyboardInterrupt and SystemExit inside a Python controller ----------------

@pytest.mark.parametrize("exc", [KeyboardInterrupt, SystemExit])
def test_base_exceptions_in_the_controller_propagate(exc):
    def ctl(t, q, qd):
        if t > 0.1:
            raise exc()
        return (0.0, 0.0)

    sim = elbow.Simulation(PASSIVE, controller=ctl)
    with pytest.raises(exc):
        sim.run_until(1.0)
    assert 0.09 < sim.time < 0.11  # stopped where it was raised
    sim2 = elbow.Simulation(PASSIVE, controller=ctl)
    with pytest.raises(exc):
        while sim2.step() is None:
            pass
    with pytest.raises(exc):  # the constructor calls the controller at t = 0
        elbow.Simulation(PASSIVE, controller=lambda t, q, qd: (_ for _ in ()).throw(exc()))


def _pd(t, q, qd):
    """A controller that is a function of its arguments only (PD about q = 0)."""
    return (-2.0 * q[0] - 0.5 * qd[0], -1.0 * q[1] - 0.2 * qd[1])


def _same_run(sim, ref):
    np.testing.assert_array_equal(sim.state[0], ref.state[0])
    np.testing.assert_array_equal(sim.state[1], ref.state[1])
    a, b = sim.summary(), ref.summary()
    assert a["steps"] == b["steps"] and a["final"] == b["final"] and a["energy"] == b["energy"]


@pytest.mark.parametrize("exc", [KeyboardInterrupt, SystemExit])
@pytest.mark.parametrize("how", ["run_until", "step"])
def test_a_run_goes_on_after_an_interrupt_inside_the_controller(exc, how):
    """A signal handler's exception (Ctrl-C: KeyboardInterrupt; a SIGTERM handler calling
    sys.exit: SystemExit) arrives once, in the middle of a step's controller calls. It is
    raised; the state up to there is kept, every step whole; the run then goes on exactly as
    one that was never interrupted."""
    calls = [0]

    def interrupted(t, q, qd):
        calls[0] += 1
        if calls[0] == 502:  # an inner RK4 stage of step 126
            raise exc()
        return _pd(t, q, qd)

    sim = elbow.Simulation(PASSIVE, controller=interrupted)
    ref = elbow.Simulation(PASSIVE, controller=_pd)
    with pytest.raises(exc):
        if how == "run_until":
            sim.run_until(1.0)
        else:
            while sim.step() is None:
                pass
    t = sim.time
    assert sim.outcome is None and 0.1 < t < 0.2
    assert ref.run_until(t) is None and ref.time == t
    _same_run(sim, ref)
    assert sim.run_until(2.0) is None and ref.run_until(2.0) is None
    _same_run(sim, ref)
    assert sim.run_until(20.0) == "completed" == ref.run_until(20.0)
    _same_run(sim, ref)


def test_an_exception_in_the_controller_is_still_an_outcome():
    sim = elbow.Simulation(PASSIVE, controller=lambda t, q, qd: 1 / 0 if t > 0.1 else (0, 0))
    assert sim.run_until(1.0) == "controller_failed"


# --- item 24: allocations that cannot be had ---------------------------------------------

def _in_child(code: str) -> str:
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])  # SIGABRT: -6
    return r.stdout.strip()


def test_a_broadcasting_slip_raises_memory_error_not_abort():
    out = _in_child("""
import numpy as np, elbow
arm = elbow.Arm.preset("default")
a, b = np.zeros((100000, 1, 2)), np.zeros((100000, 2))
for f in (elbow.coriolis, elbow.energy, lambda arm, a, b: elbow.forward_dynamics(arm, a, b, b),
          lambda arm, a, b: elbow.linearize(arm, a, b, b)):
    try:
        f(arm, a, b)
        print("returned")
    except MemoryError as e:
        print("MemoryError", e)
""")
    lines = out.splitlines()
    assert len(lines) == 4 and all(line.startswith("MemoryError") for line in lines), out
    assert "GiB" in lines[0]


def test_shapes_whose_size_overflows_raise_value_error():
    a = np.broadcast_to(np.zeros(2), (2**40, 1, 2))  # no memory behind them
    b = np.broadcast_to(np.zeros(2), (1, 2**40, 2))
    with pytest.raises(ValueError, match="too large"):
        elbow.coriolis(ARM, a, b)


def test_too_many_frames_raise_memory_error():
    out = _in_child("""
import numpy as np, elbow
try:
    elbow._elbow.render_arms((1.0, 1.0), (True, True), np.zeros((10**6, 2)), (500, 500), 2.2)
    print("returned")
except MemoryError:
    print("MemoryError")
""")
    assert out == "MemoryError"


# --- item 19: fork after the parallel path -----------------------------------------------

def _parallel_work(_):
    x = np.zeros((200_000, 2))
    m = elbow.mass_matrix(ARM, x)
    env = AcrobotVectorEnv(num_envs=2048)
    env.reset(seed=1)
    obs, *_ = env.step(np.ones(2048, dtype=np.int64))
    reach = ReachVectorEnv(num_envs=2048)
    reach.reset(seed=1)
    ro, *_ = reach.step(np.zeros((2048, 2)))
    return float(m[0, 0, 0]), float(obs[0, 0]), float(ro[0, 0])


def test_forked_children_after_the_parallel_path_do_not_hang():
    want = _parallel_work(None)  # the parent uses the thread pool first
    pool = multiprocessing.get_context("fork").Pool(2)
    try:
        got = pool.map_async(_parallel_work, range(4)).get(timeout=120)
    finally:
        pool.terminate()
    assert got == [want] * 4


# --- item 20: Reach never emits non-finite values ----------------------------------------

@pytest.mark.parametrize("integrator", ["rk4", "semi_implicit_euler"])
def test_reach_stays_finite_under_random_in_space_actions(integrator):
    env = ReachVectorEnv(num_envs=400, integrator=integrator)
    env.reset(seed=3)
    env.action_space.seed(3)
    diverged = 0
    for _ in range(400):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert np.isfinite(obs).all() and np.isfinite(r).all()
        assert np.isfinite(env._state).all()
        if "diverged" in info:
            assert (term[info["_diverged"]]).all() and info["diverged"].dtype == bool
            diverged += int(info["diverged"].sum())
    if integrator == "semi_implicit_euler":
        assert diverged > 0  # the runaway episodes are flagged, not hidden


def test_single_reach_env_flags_divergence():
    env = gym.make("elbow/Reach-v0", integrator="semi_implicit_euler")
    env.reset(seed=0)
    env.action_space.seed(0)
    flagged = 0
    for _ in range(3000):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert np.isfinite(obs).all() and np.isfinite(r)
        if term or trunc:
            flagged += bool(info.get("diverged"))
            env.reset()
    assert flagged > 0


@pytest.mark.parametrize("integrator", ["rk4", "dopri45"])
def test_one_env_failing_never_raises_for_the_others(integrator):
    a = ReachVectorEnv(num_envs=8, integrator=integrator)
    b = ReachVectorEnv(num_envs=8, integrator=integrator)
    a.reset(seed=5)
    b.reset(seed=5)
    a._state[2, 2:] = [1e30, -1e30]  # this env's next step cannot stay finite (or fails)
    tau = np.full((8, 2), 3.0)
    obs, r, term, trunc, info = a.step(tau)
    want, *_ = b.step(tau)
    assert np.isfinite(obs).all() and np.isfinite(r).all() and np.isfinite(a._state).all()
    assert term[2] and info["diverged"][2] and info["diverged"].sum() == 1
    keep = np.arange(8) != 2
    np.testing.assert_array_equal(obs[keep], want[keep])


# --- item 23: pickling and deep copies of the acrobot ------------------------------------

def _same_future(env, other, actions):
    for a in actions:
        o1, r1, t1, *_ = env.step(a)
        o2, r2, t2, *_ = other.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert np.all(r1 == r2) and np.all(t1 == t2)


@pytest.mark.parametrize("kwargs", [{}, {"dt": 0.1, "book_or_nips": "nips"}])
def test_acrobot_pickles_and_deep_copies(kwargs):
    env = gym.make("elbow/Acrobot-v1", **kwargs)
    env.reset(seed=7)
    env.step(1)
    for duplicate in (lambda e: pickle.loads(pickle.dumps(e)), copy.deepcopy):
        other = duplicate(env)
        assert other.unwrapped.dt == env.unwrapped.dt
        _same_future(env, other, [2, 0, 1, 2, 2])
        env.reset(seed=8)
        other.reset(seed=8)
        _same_future(env, other, [0, 2, 1])


@pytest.mark.parametrize("fast", [False, True])
def test_acrobot_vector_env_pickles_and_deep_copies(fast):
    env = AcrobotVectorEnv(num_envs=5, fast=fast, dt=0.15)
    env.reset(seed=2)
    acts = [np.array([0, 1, 2, 1, 0]), np.array([2, 2, 2, 0, 0])] * 3
    for duplicate in (lambda e: pickle.loads(pickle.dumps(e)), copy.deepcopy):
        other = duplicate(env)
        assert other.fast == fast and other.dt == 0.15
        _same_future(env, other, acts)


def test_arm_task_vector_envs_pickle():
    for env in (ReachVectorEnv(num_envs=3), WallPushVectorEnv(num_envs=3)):
        env.reset(seed=4)
        _same_future(env, pickle.loads(pickle.dumps(env)), [np.ones((3, 2))] * 4)


# --- item 26: the quieter ones -----------------------------------------------------------

@pytest.mark.parametrize("bad", [
    ["1.0", "2.0"],
    [b"1", b"2"],
    np.array([1 + 2j, 0]),
    np.array(["2020-01-01", "2020-01-02"], dtype="datetime64[D]"),
    np.array([np.timedelta64(1, "s"), np.timedelta64(2, "s")]),
    [object(), 1.0],
], ids=["str", "bytes", "complex", "datetime64", "timedelta64", "object"])
def test_non_numeric_inputs_are_refused(bad):
    with pytest.raises(TypeError, match="real numbers"):
        elbow.mass_matrix(ARM, bad)
    with pytest.raises(TypeError, match="real numbers"):
        elbow.coriolis(ARM, [0.0, 0.0], bad)


def test_real_inputs_of_any_dtype_and_layout_still_convert():
    want = elbow.mass_matrix(ARM, [[0.1, 0.2], [0.3, 0.4]])
    for q in ([[0.1, 0.2], [0.3, 0.4]], np.array([[0.1, 0.2], [0.3, 0.4]], dtype=">f8"),
              np.array([[0.1, 0.2, 9], [0.3, 0.4, 9]])[:, :2]):
        np.testing.assert_array_equal(elbow.mass_matrix(ARM, q), want)
    np.testing.assert_array_equal(
        elbow.mass_matrix(ARM, np.array([1, 2], dtype=np.int8)), elbow.mass_matrix(ARM, [1.0, 2.0])
    )
    # Real numbers NumPy keeps as objects (ints beyond 64 bits, fractions) convert too.
    from fractions import Fraction
    np.testing.assert_array_equal(
        elbow.coriolis(ARM, [Fraction(1, 2), 1], [10**30, 0.25]),
        elbow.coriolis(ARM, [0.5, 1.0], [1e30, 0.25]),
    )


def test_non_contiguous_and_foreign_byte_order_actions():
    env, ref = AcrobotVectorEnv(num_envs=4), AcrobotVectorEnv(num_envs=4)
    env.reset(seed=1)
    ref.reset(seed=1)
    a = np.array([0, 9, 1, 9, 2, 9, 1, 9], dtype=np.int64)[::2]
    o1, *_ = env.step(a)
    o2, *_ = ref.step(np.ascontiguousarray(a))
    np.testing.assert_array_equal(o1, o2)
    o1, *_ = env.step(np.array([2, 1, 0, 1], dtype=">i8"))
    o2, *_ = ref.step(np.array([2, 1, 0, 1]))
    np.testing.assert_array_equal(o1, o2)


@pytest.mark.parametrize("make", [
    lambda: AcrobotVectorEnv(num_envs=2),
    lambda: ReachVectorEnv(num_envs=2),
    lambda: WallPushVectorEnv(num_envs=2),
], ids=["acrobot", "reach", "wallpush"])
def test_vector_envs_need_a_reset_before_step(make):
    env = make()
    with pytest.raises(ResetNeeded):
        env.step(env.action_space.sample())
    env.reset(seed=0)
    env.step(env.action_space.sample())


def test_missing_files_raise_file_not_found(tmp_path):
    missing = tmp_path / "missing.toml"
    for call in (lambda: elbow.simulate(missing), lambda: elbow.Simulation(missing),
                 lambda: elbow.Arm.from_file(missing)):
        with pytest.raises(FileNotFoundError, match="cannot read"):
            call()
        with pytest.raises(ValueError):  # as before: every input error is a ValueError
            call()
    assert issubclass(elbow.MissingFileError, FileNotFoundError)


def test_missing_measured_runs_raise_file_not_found(tmp_path):
    """identify's logs too (as runs or held out), with the command's message."""
    missing = tmp_path / "missing.csv"
    arm = elbow.Arm.preset("dfki-acrobot")
    for call in (lambda: elbow.identify(missing, arm=arm),
                 lambda: elbow.identify([missing], arm=arm),
                 lambda: elbow.identify(ROOT / "examples" / "sysid" / "nothing.csv", arm=arm,
                                        holdout=missing)):
        with pytest.raises(FileNotFoundError, match="cannot read .*missing.csv|nothing.csv"):
            call()


@pytest.mark.parametrize("bad", [
    np.zeros((3, 2), dtype=complex),
    np.zeros((3, 2)).astype(str),
    np.zeros((3, 2)).astype(bytes),
    np.zeros((3, 2), dtype="datetime64[s]"),
    np.zeros((3, 2), dtype="timedelta64[s]"),
    np.array([[object()] * 2] * 3),
], ids=["complex", "str", "bytes", "datetime64", "timedelta64", "object"])
@pytest.mark.parametrize("task", [ReachVectorEnv, WallPushVectorEnv])
def test_arm_task_actions_must_be_real_numbers(task, bad):
    """Item 26's class for the envs' actions: torques that are not real numbers raise
    TypeError (they were cast: complex parts dropped, strings parsed); real ones of any
    dtype, strides and byte order act as their float64 values."""
    env = task(num_envs=3)
    env.reset(seed=0)
    with pytest.raises(TypeError, match="real numbers"):
        env.step(bad)
    single = gym.make(f"elbow/{'Reach-v0' if task is ReachVectorEnv else 'WallPush-v0'}")
    single.reset(seed=0)
    with pytest.raises(TypeError, match="real numbers"):
        single.step(bad[0])
    ref = task(num_envs=3)
    ref.reset(seed=0)
    env.reset(seed=0)
    want = ref.step(np.full((3, 2), 1.0))[0]
    for a in (np.ones((3, 2), dtype=np.float32), np.ones((3, 2), dtype=">i2"),
              np.ones((3, 4))[:, ::2], [[1, 1]] * 3, np.ones((3, 2), dtype=bool)):
        env.reset(seed=0)
        np.testing.assert_array_equal(env.step(a)[0], want)


@pytest.mark.parametrize("kwargs", [
    {"effort": np.nan}, {"effort": -1.0}, {"max_episode_steps": -5}, {"max_episode_steps": 0},
    {"max_episode_steps": 2.5}, {"max_rate": 0.0}, {"max_rate": np.nan},
])
def test_bad_arm_task_settings_are_refused(kwargs):
    for make in (ReachVectorEnv, WallPushVectorEnv):
        with pytest.raises(ValueError):
            make(num_envs=2, **kwargs)
    if "max_episode_steps" not in kwargs:  # gym.make's own argument (TimeLimit)
        with pytest.raises(ValueError):
            gym.make("elbow/Reach-v0", **kwargs)


def test_acrobot_max_episode_steps_is_checked():
    with pytest.raises(ValueError, match="max_episode_steps"):
        AcrobotVectorEnv(num_envs=2, max_episode_steps=-5)


def test_numpy_scalars_and_arrays_in_scenario_dicts():
    d = tomllib.loads(PASSIVE.read_text())
    want = elbow.simulate(d).data
    d["dt"] = np.float64(d["dt"])
    d["duration"] = np.float32(10.0)  # exactly 10
    d["initial"]["q"] = np.array([0.0, 1.2])
    d["initial"]["qd"] = [np.float32(0), np.int64(0)]
    np.testing.assert_array_equal(elbow.simulate(d).data, want)


def test_memory_refused_under_an_address_space_limit_raises_memory_error():
    """With the address space capped (as a batch scheduler caps a job), allocations of a
    few GiB are refused: each call raises MemoryError and the interpreter lives on."""
    out = _in_child(f"""
import resource, numpy as np, elbow
arm = elbow.Arm.preset("default")
vm = [int(l.split()[1]) * 1024 for l in open("/proc/self/status") if l.startswith("VmSize")][0]
resource.setrlimit(resource.RLIMIT_AS, (vm + 700 * 2**20, resource.RLIM_INFINITY))
text = open({str(PASSIVE)!r}).read().replace("duration = 10.0", "duration = 8000.0")
calls = {{
    "coriolis": lambda: elbow.coriolis(arm, np.zeros((10**4, 1, 2)), np.zeros((10**4, 2))),
    "simulate": lambda: elbow.simulate(text),
}}
for name, call in calls.items():
    try:
        call()
        print(name, "returned")
    except MemoryError:
        print(name, "MemoryError")
print(float(elbow.mass_matrix(arm, [0.0, 0.0])[0, 0]) > 0)
""")
    assert out.splitlines() == ["coriolis MemoryError", "simulate MemoryError", "True"], out


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    preset=st.sampled_from(elbow.Arm.presets()),
    integrator=st.sampled_from(["rk4", "semi_implicit_euler", "euler", "dopri45"]),
    dt=st.floats(1e-3, 0.2),
    task=st.sampled_from([ReachVectorEnv, WallPushVectorEnv]),
    seed=st.integers(0, 2**16),
    bang=st.booleans(),
)
def test_arm_tasks_never_emit_non_finite_values(preset, integrator, dt, task, seed, bang):
    """The generator of item 20's class: any arm preset, integrator and step, random or
    bang-bang actions inside the action space; every observation and reward stays finite and
    nothing raises."""
    kwargs = {"arm": preset, "integrator": integrator, "dt": dt}
    if task is WallPushVectorEnv:
        arm = elbow.Arm.preset(preset)
        kwargs["wall_x"] = 0.5 * (arm.inner_reach + arm.reach)
    env = task(num_envs=16, **kwargs)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    for _ in range(60):
        a = env.action_space.sample()
        if bang:
            a = np.sign(a) * env.max_torque
        obs, r, term, trunc, info = env.step(a)
        assert np.isfinite(obs).all() and np.isfinite(r).all()
