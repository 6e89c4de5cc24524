"""The hostile user's Python cases, generated (issue 18, items 19-26): one generator per
class of the cases in test_hostile.py (non-finite inputs, input kinds, allocation sizes,
every Arm field's round trips, fork after any parallel path, interrupts at any controller
call, two threads on one env). Each keeps its example count small: the suite runs on 2
cores in CI.
"""

from __future__ import annotations

import copy
import pickle
import sys
import threading
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from test_hostile import ARM, PASSIVE, _only_clear_runtime_errors, _pd, _same_run, _threads

import elbow
from elbow.envs.acrobot import AcrobotVectorEnv
from elbow.envs.arm_tasks import ReachVectorEnv

# Every vectorised function, with its number of (..., 2) inputs.
FUNCTIONS = {
    "forward_kinematics": 1, "jacobian": 1, "ik": 1, "ik_all": 1, "mass_matrix": 1,
    "gravity": 1, "joint_torques": 2, "coriolis": 2, "energy": 2, "forward_dynamics": 3,
    "inverse_dynamics": 3, "linearize": 3,
}


def _reachable(n: int, rng) -> np.ndarray:
    """n tip targets well inside the default arm's workspace (0 < r < 2), for ik."""
    r, a = rng.uniform(0.3, 1.7, n), rng.uniform(-np.pi, np.pi, n)
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)


def _inputs(name: str, lead: tuple, rng) -> list[np.ndarray]:
    n = int(np.prod(lead, dtype=np.int64))
    if name.startswith("ik"):
        return [_reachable(n, rng).reshape(*lead, 2)]
    return [rng.uniform(-3, 3, (*lead, 2)) for _ in range(FUNCTIONS[name])]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    name=st.sampled_from(sorted(FUNCTIONS)),
    lead=st.sampled_from([(), (7,), (3, 5), (elbow._elbow.PARALLEL_MIN + 17,)]),
    which=st.integers(0, 2),
    bad=st.sampled_from([np.nan, np.inf, -np.inf]),
    where=st.floats(0, 1, exclude_max=True),
    component=st.integers(0, 1),
    seed=st.integers(0, 2**16),
)
def test_non_finite_inputs_name_their_first_row(name, lead, which, bad, where, component, seed):
    """Item 26's class (non-finite inputs), serial and parallel: a NaN or infinity anywhere in
    any input raises ValueError naming the input and, when batched, the first bad row's index
    (a second bad value later in C order does not change it); never a panic."""
    rng = np.random.default_rng(seed)
    xs = _inputs(name, lead, rng)
    which = which % len(xs)
    n = int(np.prod(lead, dtype=np.int64))
    flat = xs[which].reshape(n, 2)
    row = int(where * n)
    flat[row, component] = bad
    if row + 1 < n:
        flat[-1, 1 - component] = np.nan  # a later one: the first is reported
    with pytest.raises(ValueError) as e:
        getattr(elbow, name)(ARM, *xs)
    msg = str(e.value)
    assert "finite" in msg, msg
    if lead:
        idx = np.unravel_index(row, lead)
        want = "(" + ", ".join(str(int(i)) for i in idx) + (",)" if len(idx) == 1 else ")")
        assert msg.endswith(f"(at index {want})"), msg


_DTYPES = ["f2", "f4", "f8", ">f8", "i1", "i8", "u2", "u8", "?",
           "c8", "c16", "U3", "S3", "M8[s]", "m8[s]", "O-real", "O-str"]


@settings(max_examples=60, deadline=None)
@given(
    name=st.sampled_from(sorted(FUNCTIONS)),
    dtype=st.sampled_from(_DTYPES),
    layout=st.sampled_from(["c", "fortran", "strided", "reversed", "broadcast"]),
    seed=st.integers(0, 2**16),
)
def test_input_kinds_convert_or_are_type_errors(name, dtype, layout, seed):
    """Item 26's class (input kinds): real dtypes of any width, byte order and layout give
    exactly the float64 result; complex, strings, bytes, dates, durations and objects that
    are not real numbers raise TypeError naming the input."""
    rng = np.random.default_rng(seed)
    base = rng.integers(0, 2, (4, 2)).astype(np.float64) * 0.5 + 0.25  # exact in f2
    if name.startswith("ik"):
        base = base + 0.5  # 0.75..1.25: reachable
    if dtype == "O-real":
        x = np.array([[float(v) for v in r] for r in base], dtype=object)
    elif dtype == "O-str":
        x = base.astype(str).astype(object)
    elif dtype[0] in "fc>":
        x = base.astype(dtype)
    elif dtype[0] in "iu?":
        x = (base > 0.5).astype(dtype)
    else:
        x = base.astype("i8").astype(dtype)
    if layout == "fortran":
        x = np.asfortranarray(x)
    elif layout == "strided":
        x = np.repeat(x, 2, axis=0)[::2]
    elif layout == "reversed":
        x = x[::-1]
    elif layout == "broadcast":
        x = np.broadcast_to(x[:1], (4, 2))
    others = [np.full((4, 2), 0.3)] * (FUNCTIONS[name] - 1)
    f = getattr(elbow, name)
    real = dtype in ("f2", "f4", "f8", ">f8", "i1", "i8", "u2", "u8", "?", "O-real")
    if real:
        got = f(ARM, x, *others)
        want = f(ARM, np.asarray(x).astype(np.float64), *others)
        for g, w in zip(got if isinstance(got, tuple) else (got,),
                        want if isinstance(want, tuple) else (want,), strict=True):
            np.testing.assert_array_equal(g, w)
    else:
        with pytest.raises(TypeError, match="real numbers"):
            f(ARM, x, *others)


@settings(max_examples=40, deadline=None)
@given(
    name=st.sampled_from(sorted(FUNCTIONS)),
    a_exps=st.lists(st.integers(11, 30), min_size=1, max_size=2),
    b_exps=st.lists(st.integers(11, 30), min_size=1, max_size=2),
)
def test_huge_broadcasts_are_refused_before_allocating(name, a_exps, b_exps):
    """Item 24's class (allocation sizes): inputs that broadcast to 2^44 rows or more (views
    with no memory behind them; the outputs alone would be beyond any address space) raise
    MemoryError (the memory cannot be had) or ValueError (the size overflows) at once;
    nothing is allocated, nothing aborts."""
    assume(sum(a_exps) + sum(b_exps) >= 44)
    # NumPy's own limit: a view's size in bytes (2^(sum + 1) float64) below 2^63.
    assume(sum(a_exps) <= 58 and sum(b_exps) <= 58)
    a_dims, b_dims = [2**e for e in a_exps], [2**e for e in b_exps]
    k = FUNCTIONS[name]
    if k == 1:  # one input: its own (leading) shape is the huge one
        assume(sum(a_exps) + sum(b_exps) <= 58)
        args = [np.broadcast_to(np.full(2, 0.5), (*a_dims, *b_dims, 2))]
    else:
        a = np.broadcast_to(np.full(2, 0.5), (*a_dims, *([1] * len(b_dims)), 2))
        b = np.broadcast_to(np.full(2, 0.5), (*b_dims, 2))
        args = [a] + [b] * (k - 1)
    with pytest.raises((MemoryError, ValueError)) as e:
        getattr(elbow, name)(ARM, *args)
    assert "allocate" in str(e.value) or "too large" in str(e.value), str(e.value)


_ARM_FIELDS = dict(
    mass=st.floats(1e-2, 1e2), length=st.floats(1e-2, 10), frac=st.floats(0, 1),
    inertia=st.floats(1e-4, 10), about_joint=st.booleans(), gravity=st.floats(0, 20),
    friction=st.tuples(st.floats(0, 5), st.floats(0, 5)),
    torque_limit=st.one_of(st.none(), st.tuples(st.floats(1e-2, 100), st.floats(1e-2, 100))),
    actuated=st.tuples(st.booleans(), st.booleans()),
    coulomb=st.tuples(st.floats(0, 2), st.floats(0, 2)),
    coulomb_speed=st.floats(1e-3, 1), coulomb_time=st.floats(0, 1e-2),
    rotor_inertia=st.tuples(st.floats(0, 1e-3), st.floats(0, 1e-3)),
    gear_ratio=st.tuples(st.floats(-50, 50), st.floats(-50, 50)),
)
_GETTERS = ["link1", "link2", "gravity", "friction", "torque_limit", "actuated", "coulomb",
            "coulomb_speed", "coulomb_time", "rotor_inertia", "gear_ratio"]


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(**_ARM_FIELDS)
def test_every_arm_field_round_trips(mass, length, frac, inertia, about_joint, gravity, friction,
                                     torque_limit, actuated, coulomb, coulomb_speed, coulomb_time,
                                     rotor_inertia, gear_ratio):
    """Item 21's class: every field of an Arm survives pickle, deepcopy, to_toml/from_toml
    and repr/eval, field by field (an arm the library refuses is a ValueError, and skipped)."""
    key = "joint_inertia" if about_joint else "inertia"
    link1 = {"mass": mass, "length": length, "com": frac * length, key: inertia}
    link2 = {"mass": 2 * mass, "length": length / 2, "com": frac * length / 2, key: inertia}
    try:
        arm = elbow.Arm(link1=link1, link2=link2, gravity=gravity, friction=friction,
                        torque_limit=torque_limit, actuated=actuated, coulomb=coulomb,
                        coulomb_speed=coulomb_speed, coulomb_time=coulomb_time,
                        rotor_inertia=rotor_inertia, gear_ratio=gear_ratio)
    except ValueError:
        return
    copies = {
        "pickle": pickle.loads(pickle.dumps(arm)),
        "deepcopy": copy.deepcopy(arm),
        "copy": copy.copy(arm),
        "toml": elbow.Arm.from_toml(arm.to_toml()),
        "repr": eval(repr(arm), {"Arm": elbow.Arm}),
    }
    for how, other in copies.items():
        assert other == arm, how
        for g in _GETTERS:
            assert getattr(other, g) == getattr(arm, g), (how, g)


def _fork_child_runs(work) -> str:
    """`work()` in a child made by os.fork() (what multiprocessing's fork start method does);
    its printed result, or a failure if the child hangs (60 s) or dies."""
    import os
    import select
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: run, report, leave without the parent's atexit handlers
        try:
            os.write(write, repr(work()).encode())
        finally:
            os._exit(0)
    os.close(write)
    ready, _, _ = select.select([read], [], [], 60)
    if not ready:
        os.kill(pid, 9)
        os.waitpid(pid, 0)
        pytest.fail("the forked child hung")
    out = os.read(read, 1 << 16).decode()
    os.close(read)
    os.waitpid(pid, 0)
    return out


_BIG = elbow._elbow.PARALLEL_MIN + 5


def _sums(name):
    """Call vectorised function `name` on _BIG states (its parallel path): its outputs' sums."""
    out = getattr(elbow, name)(ARM, *_inputs(name, (_BIG,), np.random.default_rng(0)))
    return [float(o.sum()) for o in (out if isinstance(out, tuple) else (out,))]


_PARALLEL_CALLS = {
    **{name: (lambda name=name: _sums(name)) for name in FUNCTIONS},
    "acrobot": lambda: float(AcrobotVectorEnv(num_envs=1100).reset(seed=0)[0].sum()),
    "acrobot-fast": lambda: float(AcrobotVectorEnv(num_envs=1100, fast=True).reset(seed=0)[0].sum()),
    "reach": lambda: float(ReachVectorEnv(num_envs=1100).reset(seed=0)[0].sum()),
}


def _step_env(make, action):
    env = make()
    env.reset(seed=0)
    return float(env.step(action(env))[0].sum())


_PARALLEL_CALLS["acrobot-step"] = lambda: _step_env(
    lambda: AcrobotVectorEnv(num_envs=1100), lambda e: np.ones(1100, dtype=np.int64))
_PARALLEL_CALLS["reach-step"] = lambda: _step_env(
    lambda: ReachVectorEnv(num_envs=1100), lambda e: np.full((1100, 2), 0.5))


@pytest.mark.skipif(sys.platform != "linux", reason="fork")
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(parent=st.sampled_from(sorted(_PARALLEL_CALLS)), child=st.sampled_from(sorted(_PARALLEL_CALLS)))
def test_fork_after_any_parallel_call(parent, child):
    """Item 19's class: whichever parallel path the parent used (every vectorised function
    above PARALLEL_MIN states, the vector envs above 1024), a forked child's parallel call
    of any kind finishes, with the parent's result."""
    _PARALLEL_CALLS[parent]()
    want = repr(_PARALLEL_CALLS[child]())
    assert _fork_child_runs(_PARALLEL_CALLS[child]) == want


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    exc=st.sampled_from([KeyboardInterrupt, SystemExit, GeneratorExit]),
    at_call=st.integers(1, 400),
    integrator=st.sampled_from(["rk4", "euler", "semi_implicit_euler", "dopri45"]),
    period=st.sampled_from([None, 0.005]),
    how=st.sampled_from(["run_until", "step", "set_state"]),
)
def test_interrupts_anywhere_leave_a_run_that_goes_on(exc, at_call, integrator, period, how):
    """Item 22's class: a signal handler's exception raised once, at any controller call
    (any integrator stage, with or without a zero-order hold, inside step, run_until or
    set_state): it is raised, and the run then goes on exactly as one never interrupted."""
    d = tomllib.loads(PASSIVE.read_text())
    d.update(integrator=integrator, duration=0.6)
    if period is not None:
        d["control_rate"] = 1.0 / period
    calls = [0]

    def interrupted(t, q, qd):
        calls[0] += 1
        if calls[0] == at_call:
            raise exc()
        return _pd(t, q, qd)

    raised = False
    try:
        sim = elbow.Simulation(d, controller=interrupted)
    except exc:  # the constructor's call at t = 0 was the one: raised, as from any call
        assert at_call == 1
        raised = True
        sim = elbow.Simulation(d, controller=interrupted)
    ref = elbow.Simulation(d, controller=_pd)

    def both(call):  # the same call on both runs, whether the first raises or not
        try:
            call(sim)
        finally:
            call(ref)

    try:
        if how == "run_until":
            sim.run_until(0.6)
        while sim.outcome is None and calls[0] < at_call:
            if how == "set_state":
                both(lambda s: s.set_state(*s.state))
            both(lambda s: s.step())
    except exc:
        raised = True
    assert raised or calls[0] < at_call
    assert sim.outcome is None or sim.outcome[0] == "completed"
    ref.run_until(sim.time)
    _same_run(sim, ref)
    assert sim.run_until(0.6) == "completed" == ref.run_until(0.6)
    _same_run(sim, ref)


@pytest.mark.parametrize("pair", ["step+reset", "reset+reset", "read+reset", "step+read"])
@pytest.mark.parametrize("make", [
    lambda: AcrobotVectorEnv(num_envs=1100),  # above 1024: the parallel path
    lambda: ReachVectorEnv(num_envs=1100),
], ids=["acrobot", "reach"])
def test_two_threads_on_one_env_in_any_combination(make, pair):
    """Item 25's class: two threads using one vector env at once, any two of step, reset and
    reading its state through a function: each call finishes or raises a clear RuntimeError
    (never a PanicException), and the env works from one thread afterwards."""
    env = make()
    env.reset(seed=0)
    zero = env.action_space.sample() * 0
    state = env.state if hasattr(env, "state") else env._state
    ops = {
        "step": lambda: env.step(zero),
        "reset": lambda: env.reset(seed=1),
        "read": lambda: elbow.mass_matrix(ARM, state[:, :2]),
    }
    which = iter(ops[p] for p in pair.split("+"))
    lock = threading.Lock()

    def work():
        with lock:
            op = next(which)
        for _ in range(8 if op is ops["reset"] else 40):
            op()

    _only_clear_runtime_errors(_threads(work))
    obs, *_ = env.step(zero)
    assert np.isfinite(obs).all()
