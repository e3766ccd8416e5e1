"""The module as a NumPy and Ruckig user expects it (issue 27): array-likes
in, the right exception classes, messages naming the Python argument,
nothing accepted in silence, real signatures, pickle/copy/==, a cached
summary, Ctrl-C, the GIL released, and every README snippet run."""

import copy
import inspect
import math
import pathlib
import pickle
import re
import signal
import threading
import time

import numpy as np
import pytest

import waiter

ROOT = pathlib.Path(__file__).resolve().parents[3]
READY = [0, -0.785398, 0, -2.356194, 0, 1.570796, 0.785398]


# 1. every Python snippet of the READMEs runs
def snippets():
    for readme in (ROOT / "README.md", ROOT / "crates" / "python" / "README.md"):
        for k, block in enumerate(re.findall(r"```python\n(.*?)```", readme.read_text(), re.S)):
            yield pytest.param(block, id=f"{readme.parent.name}-{k}")


@pytest.mark.parametrize("block", list(snippets()))
def test_readme_snippets_run(block, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(block, "README", "exec"), {})


def test_there_are_readme_snippets():
    assert len(list(snippets())) >= 1


# 2. inputs: any sequence or array of the right length, 0-d arrays as
# scalars; booleans are not numbers
@pytest.mark.parametrize(
    "position",
    [(0.35, 0.1, 0.5), [0.35, 0.1, 0.5], np.array([0.35, 0.1, 0.5]), np.array([0.35, 0.1, 0.5]).astype(">f8")],
)
def test_ik_takes_any_sequence(position):
    expected = waiter.ik((0.35, 0.1, 0.5))
    assert waiter.ik(position) == expected


@pytest.mark.parametrize(
    "times",
    [[0.1, 0.5, 1.0], (0.1, 0.5, 1.0), np.array([0.1, 0.5, 1.0], dtype=np.float32), np.array([0, 1, 1]), np.array([0.1, 0.5, 1.0]).astype(">f8")],
)
def test_state_at_takes_any_sequence(times):
    p = waiter.profile(0.4, 0.3, 0.7, 0.4, 9.0)
    expected = p.state_at(np.asarray(times, dtype=float))
    assert np.array_equal(p.state_at(times), expected)
    assert expected.shape == (3, 4)


def test_scalars_from_numpy_and_0d_arrays():
    p = waiter.profile(np.float32(0.4), np.array(0.3), 0.7, np.float64(0.4), 9)
    assert p == waiter.profile(float(np.float32(0.4)), 0.3, 0.7, 0.4, 9.0)
    assert p.state_at(np.array(0.5)) == p.state_at(0.5)
    assert p.state_at(1) == p.state_at(1.0)
    assert waiter.stability(direction=np.array([1.0, 0.0])) == waiter.stability(direction=(1, 0))
    assert waiter.fk(np.array(READY)) == waiter.fk(READY)


@pytest.mark.parametrize(
    "call",
    [
        lambda: waiter.plan(velocity=True),
        lambda: waiter.plan(move=[True, False]),
        lambda: waiter.plan(jerk=np.bool_(True)),
        lambda: waiter.profile(0.4, 0.3, 0.7, 0.4, True),
        lambda: waiter.ik([0.35, True, 0.5]),
        lambda: waiter.plan(fit=1),
        lambda: waiter.plan(order=3.0),
        lambda: waiter.plan(order=True),
    ],
)
def test_booleans_and_floats_are_not_what_they_stand_for(call):
    with pytest.raises(TypeError):
        call()


# 3. exception classes
@pytest.mark.parametrize(
    "call, exception, text",
    [
        (lambda: waiter.plan(payload=42), TypeError, "payload must be None, a file path or a dict"),
        (lambda: waiter.profile(0.4, 0.3, 0.7, 0.4, 9.0).state_at("now"), TypeError, "t must be a number"),
        (lambda: waiter.plan(velocity="fast"), TypeError, "velocity must be a number"),
        (lambda: waiter.plan(method=3), TypeError, "method must be a str"),
        (lambda: waiter.plan(order=-1), ValueError, "order is -1: must be an integer in [2, 7]"),
        (lambda: waiter.plan(order=2**70), ValueError, "order is 1180591620717411303424"),
        (lambda: waiter.profile(0.4, 0.3, 0.7, 0.4, 9.0, order=-1), ValueError, "order is -1"),
        (lambda: waiter.ik((5.0, 0.0, 0.5)), waiter.Infeasible, "out of reach"),
        (lambda: waiter.plan(move=(0, 0.4), velocity=1e-5), waiter.Infeasible, "longer than"),
        (lambda: waiter.profile(1e3, 1e-5, 1e-5, 1e-5, 9.0), waiter.Infeasible, "3600"),
    ],
)
def test_exception_classes(call, exception, text):
    with pytest.raises(exception) as info:
        call()
    assert text in str(info.value), str(info.value)


# 4. messages name the Python argument and tell the truth
@pytest.mark.parametrize(
    "call, text",
    [
        (lambda: waiter.plan(move=(math.nan, 0.4)), "move[0] is NaN"),
        (lambda: waiter.plan(via=[(0.1, math.inf)]), "via[0][1] is inf"),
        (lambda: waiter.plan(start=[0] * 6), "start has 6 numbers: expected 7"),
        (lambda: waiter.profile(0.4, 0.3, math.nan, 0.4, 9.0), "accel is NaN"),
        (lambda: waiter.ik((0.35, 0.1)), "position has 2 numbers: expected 3"),
        (lambda: waiter.plan(blend=1e9), "blend is 1e9: must be in [0, 1e3] m"),
        (lambda: waiter.plan(payload={"name": "x", "parts": [{"box": {"size": [0.1, 0.1, 0.1]}, "mass": math.nan, "position": [0, 0, 0.05]}]}), "payload['parts'][0]['mass'] is NaN"),
    ],
)
def test_messages_name_the_argument(call, text):
    with pytest.raises((ValueError, TypeError)) as info:
        call()
    message = str(info.value)
    assert text in message, message
    assert "r#move" not in message and "points" not in message


def test_move_as_a_string_is_a_type_error_without_raw_names():
    with pytest.raises(TypeError) as info:
        waiter.plan(move="ab")
    assert "move must be a sequence of numbers" in str(info.value)
    assert "r#" not in str(info.value)


def test_a_payload_dict_may_hold_numpy_values():
    box = {"name": "box", "parts": [{"box": {"size": np.array([0.1, 0.1, 0.1])}, "mass": np.float64(1.0), "position": np.zeros(3) + [0, 0, 0.05]}]}
    plain = {"name": "box", "parts": [{"box": {"size": [0.1, 0.1, 0.1]}, "mass": 1.0, "position": [0, 0, 0.05]}]}
    assert waiter.stability(box) == waiter.stability(plain)


# 5. nothing accepted in silence
def test_state_at_refuses_nan_and_rests_outside_the_profile():
    p = waiter.profile(0.4, 0.3, 0.7, 0.4, 9.0)
    with pytest.raises(ValueError, match="t is NaN"):
        p.state_at(math.nan)
    with pytest.raises(ValueError, match=r"t\[1\] is NaN"):
        p.state_at([0.1, math.nan])
    # at rest outside [0, T]: every derivative 0, the jerk too (as Ruckig)
    for t in (-1.0, p.duration, p.duration + 1.0):
        state = p.state_at(t)
        assert state[1:] == (0.0, 0.0, 0.0), (t, state)
    assert p.state_at(p.duration + 1.0)[0] == pytest.approx(0.4, abs=1e-15)
    assert p.state_at(0.0)[3] == 9.0


@pytest.mark.parametrize(
    "call, text",
    [
        (lambda: waiter.plan(tilt=False, max_tilt=math.nan), "max_tilt"),
        (lambda: waiter.plan(tilt=False, max_tilt=2.0), "max_tilt"),
        (lambda: waiter.plan(effort_weight=1.0), "effort_weight"),
        (lambda: waiter.fk([1e300] * 7), "q[0] is 1e300: outside joint 1"),
        (lambda: waiter.fk([0, 0, 0, 0, 0, 0, 0]), "q[3] is 0: outside joint 4"),
        (lambda: waiter.plan(start=[0, -0.785, 0, -0.0698, 0, 1.57, 0.785]), "start is q4 = -0.0698"),
    ],
)
def test_every_argument_is_checked(call, text):
    with pytest.raises(ValueError) as info:
        call()
    assert text in str(info.value), str(info.value)


def test_an_out_of_limit_start_is_refused_before_planning():
    start = time.perf_counter()
    with pytest.raises(ValueError):
        waiter.plan(start=[0, -0.785, 0, -0.0698, 0, 1.57, 0.785], tilt=True, velocity=1.0, jerk=30.0)
    assert time.perf_counter() - start < 0.05  # a tilting plan takes 0.4 s


# 6. signatures with the real defaults
def test_signatures_show_the_defaults():
    plan = inspect.signature(waiter.plan)
    assert plan.parameters["blend"].default == 0.03
    assert plan.parameters["velocity"].default == 0.3
    assert plan.parameters["jerk"].default == 9.0
    assert plan.parameters["method"].default == "minimum-time"
    assert plan.parameters["max_tilt"].default == 0.35
    assert plan.parameters["fit"].default is False
    assert plan.parameters["move"].default is None
    assert all(p.default is not Ellipsis for p in plan.parameters.values())
    profile = inspect.signature(waiter.profile)
    assert profile.parameters["order"].default == 3
    assert "Ellipsis" not in str(profile) and "Ellipsis" not in str(inspect.signature(waiter.stability))


# 7. Python habits
def test_plan_and_profile_pickle_copy_and_compare():
    plan = waiter.plan(via=[(0.1, 0.1)], move=[0.1, 0.25], velocity=0.25)
    again = pickle.loads(pickle.dumps(plan))
    assert again == plan and again is not plan
    assert np.array_equal(again.dq, plan.dq) and again.summary == plan.summary
    assert copy.copy(plan) == plan and copy.deepcopy(plan) == plan
    assert plan != waiter.plan()
    p = waiter.profile(0.4, 0.3, 0.7, 0.4, 9.0, order=5)
    q = pickle.loads(pickle.dumps(p))
    assert q == p and q.durations == p.durations
    assert copy.deepcopy(p) == p and p != waiter.profile(0.4, 0.3, 0.7, 0.4, 9.0)


def test_reprs_say_what_the_object_is():
    r = repr(waiter.plan())
    assert "2.023 s" in r and "2024 ticks" in r and "0.6018" in r, r
    r = repr(waiter.profile(0.4, 0.3, 0.7, 0.4, 9.0))
    assert "order 3" in r and "1.983" in r, r


def test_the_summary_is_computed_once():
    plan = waiter.plan(via=[(0.1, 0.1)], move=[0.1, 0.25])
    first = plan.summary
    start = time.perf_counter()
    for _ in range(20):
        assert plan.summary == first
    assert (time.perf_counter() - start) / 20 < 1e-3
    first["duration"] = -1  # a copy each read
    assert plan.summary["duration"] > 0


def test_ctrl_c_interrupts_a_long_plan():
    # a tilting plan through two via points, a 2 s path, takes about 0.5 s
    # (the default move's takes 20 ms since its candidates are screened);
    # the interrupt comes after 50 ms
    # (Python's own Ctrl-C handler, as in an interactive session: a process
    # started in the background by a non-interactive shell inherits SIGINT
    # ignored, and Python then installs none)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        timer = threading.Timer(0.05, lambda: signal.raise_signal(signal.SIGINT))
        start = time.perf_counter()
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            waiter.plan(
                via=[[0.0, 0.2], [0.15, 0.25, 0.05]],
                move=[0.2, 0.05, 0.05],
                tilt=True,
                velocity=0.8,
                jerk=20.0,
            )
        assert time.perf_counter() - start < 0.3
    finally:
        signal.signal(signal.SIGINT, previous)


def test_state_at_releases_the_gil_on_large_arrays():
    p = waiter.profile(0.4, 0.3, 0.7, 0.4, 9.0)
    times = np.linspace(0, p.duration, 4_000_000)
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    thread = threading.Thread(target=count)
    thread.start()
    time.sleep(0.01)
    before = len(ticks)
    states = p.state_at(times)
    during = len(ticks) - before
    stop.set()
    thread.join()
    assert states.shape == (4_000_000, 4)
    assert during >= 3, during  # the other thread ran while Rust evaluated


def test_the_module_docstring_says_what_it_does():
    doc = waiter.__doc__
    assert "tray" in doc and "waiter.plan(" in doc and "Example" in doc


# 8. the example figure
def test_the_example_figure_labels_every_panel_and_draws_the_caps(tmp_path):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import importlib.util

    spec = importlib.util.spec_from_file_location("plot_default", ROOT / "crates" / "python" / "examples" / "plot_default.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    plan = waiter.plan()
    fig = module.figure(plan)
    axes = fig.axes
    assert fig._suptitle is not None and "default move" in fig._suptitle.get_text()
    for axis in axes:
        label = axis.get_ylabel()
        assert "[" in label and "]" in label, label  # a unit
        legend = axis.get_legend()
        assert legend is not None
        # the legend sits outside the plotting area: it hides no data
        assert legend.get_bbox_to_anchor().x0 >= axis.get_window_extent().x1 - 1
    texts = [t.get_text() for axis in axes for t in axis.get_legend().get_texts()]
    assert any("velocity cap 0.3" in t for t in texts)
    assert any("jerk cap 9.0" in t for t in texts)
    # every joint's velocity limit drawn (two values on the Panda)
    limits = {j["velocity"] for j in waiter.joint_limits()}
    for limit in limits:
        assert any(f"{limit:+.3f} rad/s" in t for t in texts), (limit, texts)
    assert "profile 2.020 s" in fig._suptitle.get_text() and "stream 2.023 s" in fig._suptitle.get_text()
    # one quantity per axis: the tray panels have one curve each
    for axis in axes[:4]:
        curves = [line for line in axis.get_lines() if len(line.get_xdata()) > 2]
        assert len(curves) == 1
    assert len([line for line in axes[4].get_lines() if len(line.get_xdata()) > 2]) == 7
    fig.savefig(tmp_path / "plan.png")
    assert (tmp_path / "plan.png").stat().st_size > 10_000


def test_joint_limits_are_the_panda_s():
    joints = waiter.joint_limits()
    assert [j["name"] for j in joints] == [f"panda_joint{i}" for i in range(1, 8)]
    assert joints[3]["upper"] == pytest.approx(-0.0698) and joints[0]["acceleration"] == 15


def test_a_new_users_findings():
    # a payload that holds itself, or nests without end, is an error, not a crash
    loop = {}
    loop["self"] = loop
    with pytest.raises(ValueError, match="nests deeper"):
        waiter.stability(payload=loop)
    deep = inner = []
    for _ in range(30000):
        inner.append([])
        inner = inner[0]
    with pytest.raises(ValueError, match="nests deeper"):
        waiter.plan(payload={"name": "x", "parts": deep})
    # a plan keeps a copy of its payload dict: changing the dict later
    # changes neither the plan nor its pickle
    box = {"name": "box", "parts": [{"box": {"size": [0.1, 0.1, 0.1]}, "mass": 1.0, "position": [0, 0, 0.05]}]}
    plan = waiter.plan(payload=box)
    box["parts"][0]["mass"] = math.nan
    assert pickle.loads(pickle.dumps(plan)) == plan
    # the weight is named as the argument, numbers short
    for call in (lambda: waiter.plan(method="optimize", effort_weight=math.nan), lambda: waiter.profile(0.4, 0.3, 0.7, 0.4, 9, method="optimize", effort_weight=1e300)):
        with pytest.raises(ValueError) as info:
            call()
        assert str(info.value).startswith("effort_weight is"), str(info.value)
        assert len(str(info.value)) < 100
    with pytest.raises(waiter.Infeasible) as info:
        waiter.profile(1e9, 0.3, 0.7, 0.4, 9)
    assert "distance/velocity" in str(info.value) and "profile_duration" not in str(info.value)
    with pytest.raises(ValueError, match=r"move\[0\] is 1e300"):
        waiter.plan(move=(1e300, 0))
    with pytest.raises(ValueError) as info:
        waiter.plan(max_start_tilt=0)
    assert "--" not in str(info.value)
    # a payload dict's errors speak of the dict: no line and column
    with pytest.raises(TypeError) as info:
        waiter.plan(payload={"name": "x", "parts": [{"box": {"size": [0.1, 0.1, 0.1]}, "mass": True, "position": [0, 0, 0.05]}]})
    assert str(info.value).startswith("payload: invalid type") and "line 1" not in str(info.value)
    with pytest.raises(ValueError, match="^payload: friction is -1"):
        waiter.plan(payload={"name": "x", "friction": -1, "parts": box["parts"][:0] or [{"box": {"size": [0.1, 0.1, 0.1]}, "mass": 1.0, "position": [0, 0, 0.05]}]})
    # the bad element is named
    with pytest.raises(TypeError, match=r"move\[0\] must be a number"):
        waiter.plan(move=(None, 0.4))
    with pytest.raises(ValueError, match="velocity is an int of 401 digits"):
        waiter.plan(velocity=10**400)
    # a masked array would hand over its hidden values
    with pytest.raises(TypeError, match="masked"):
        waiter.plan(move=np.ma.masked_array([0, 0.4], mask=[0, 1]))
