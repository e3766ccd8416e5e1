"""The Python module against the command line: the same results to the last
digit, NumPy arrays of the right shapes and dtypes, and the right exception
for bad input. The `waiter` binary is $WAITER_BIN, else the workspace's
target/release or target/debug build."""

import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import waiter

ROOT = pathlib.Path(__file__).resolve().parents[3]


def binary():
    given = os.environ.get("WAITER_BIN")
    if given:
        return given
    for profile in ("release", "debug"):
        candidate = ROOT / "target" / profile / "waiter"
        if candidate.exists():
            return str(candidate)
    pytest.skip("no waiter binary: build it with cargo build -p waiter-cli")


def cli(*args):
    out = subprocess.run([binary(), *args, "--json"], capture_output=True, text=True)
    return out.returncode, json.loads(out.stdout)


def test_default_plan_equals_the_command_line():
    plan = waiter.plan()
    code, expected = cli("plan")
    assert code == 0
    assert plan.summary == expected
    assert plan.ticks == expected["ticks"] == 2024
    assert plan.duration == expected["duration"]


def test_arrays_have_the_streams_shapes_and_values(tmp_path):
    plan = waiter.plan()
    t, q, dq = plan.t, plan.q, plan.dq
    assert t.shape == (plan.ticks,) and q.shape == (plan.ticks, 7) and dq.shape == (plan.ticks, 7)
    assert t.dtype == q.dtype == dq.dtype == np.float64
    # the stream starts and ends at rest, one command per millisecond
    assert np.all(dq[0] == 0) and np.all(dq[-1] == 0)
    assert np.allclose(np.diff(t), 1e-3, rtol=0, atol=1e-15)
    # the robot integrates the commands: q[k+1] = q[k] + dq[k] * period
    assert np.allclose(q[1:], q[:-1] + dq[:-1] * plan.period, rtol=0, atol=1e-15)
    # the CSV the command line writes holds the same numbers
    path = tmp_path / "stream.csv"
    plan.write(str(path))
    rows = np.loadtxt(path, delimiter=",", skiprows=1)
    assert rows.shape == (plan.ticks, 15)
    assert np.array_equal(rows[:, 1:8], q) and np.array_equal(rows[:, 8:], dq)
    out = tmp_path / "cli.csv"
    subprocess.run([binary(), "plan", "--out", str(out)], check=True, capture_output=True)
    assert path.read_text() == out.read_text()


def test_a_path_with_a_task_equals_the_command_line(tmp_path):
    plan = waiter.plan(via=[(0.25, 0)], move=(0.25, 0.25, 0.02), blend=0.03, velocity=0.25)
    code, expected = cli("plan", "--via", "0.25,0", "--move", "0.25,0.25,0.02", "--blend", "0.03", "--velocity", "0.25")
    assert code == 0 and plan.summary == expected
    assert plan.summary["duration"] < plan.summary["stop_and_go_duration"]
    assert len(plan.summary["path"]["points"]) == 3


def test_payload_as_a_file_or_a_dict():
    box = ROOT / "robots" / "payloads" / "box-with-weight.json"
    by_file = waiter.plan(move=(0.3, 0.1), payload=str(box))
    by_dict = waiter.plan(move=(0.3, 0.1), payload=json.loads(box.read_text()))
    code, expected = cli("plan", "--move", "0.3,0.1", "--payload", str(box))
    assert code == 0 and by_file.summary == expected == by_dict.summary
    assert waiter.stability(str(box), direction=(0, 1)) == cli("stability", "--payload", str(box), "--direction", "0,1")[1]


def test_a_tray_as_a_file_or_a_dict_equals_the_command_line():
    trays = ROOT / "robots" / "trays"
    shipped = trays / "two-glasses-and-block.json"
    by_file = waiter.plan(tray=shipped)
    code, expected = cli("plan", "--tray", str(shipped))
    assert code == 0 and by_file.summary == expected
    binding = [o["name"] for o in by_file.summary["objects"] if o["binding"]]
    assert binding == ["flute"]
    # a dict with the payloads inline: the same plan as the file
    stack = json.loads((trays / "cup-on-saucer.json").read_text())
    for o in stack["objects"]:
        o["payload"] = json.loads((trays / o["payload"]).read_text())
    by_dict = waiter.plan(tray=stack)
    assert by_dict.summary == cli("plan", "--tray", str(trays / "cup-on-saucer.json"))[1]
    # pickles as its arguments, the dict copied
    import pickle
    again = pickle.loads(pickle.dumps(by_dict))
    assert again.summary == by_dict.summary
    # what a tray replaces is refused, and a failure names its object
    with pytest.raises(ValueError, match="friction with tray"):
        waiter.plan(tray=stack, friction=0.3)
    with pytest.raises(ValueError, match="payload with tray"):
        waiter.plan(tray=stack, payload=str(ROOT / "robots" / "payloads" / "cup.json"))
    with pytest.raises(ValueError, match="payload_yaw"):
        waiter.plan(tray=stack, payload_yaw=0.2)
    with pytest.raises(TypeError, match="tray must be None, a file path or a dict"):
        waiter.plan(tray=42)
    with pytest.raises(ValueError, match="no objects"):
        waiter.plan(tray={"objects": []})
    with pytest.raises(waiter.Infeasible, match="object `flute`"):
        waiter.plan(tray=shipped, accel=2.2, decel=2.2)
    # waiter.stability(tray=...) is waiter stability --tray --json
    assert waiter.stability(tray=shipped, direction=(0, 1)) == cli("stability", "--tray", str(shipped), "--direction", "0,1")[1]
    assert waiter.stability(tray=stack, margin=0.5) == cli("stability", "--tray", str(trays / "cup-on-saucer.json"), "--margin", "0.5")[1]
    with pytest.raises(ValueError, match="payload with tray"):
        waiter.stability(payload=str(ROOT / "robots" / "payloads" / "cup.json"), tray=stack)
    # the tracker judges every object at its place: the set is tracked, by
    # the same tracker as `waiter track --tray` (an ideal arm, a bump on
    # joint 4 at 0.8 s)
    tracker = waiter.Tracker(by_file)
    q = by_file.q[0].copy()
    measured, commands = [], []
    for k in range(len(by_file.t) + 300):
        if k == 800:
            q[3] += 0.01
        measured.append(q.copy())
        dq = tracker.step(k * by_file.period, q)
        commands.append(dq.copy())
        q += dq * by_file.period
    assert tracker.done
    lines = "".join(
        json.dumps({"t": k * by_file.period, "q": list(map(float, m))}) + "\n"
        for k, m in enumerate(measured)
    )
    out = subprocess.run(
        [binary(), "track", "--tray", str(shipped)], input=lines, capture_output=True, text=True, check=True
    )
    rust = np.array([json.loads(line)["dq"] for line in out.stdout.splitlines()])
    assert np.max(np.abs(rust - np.array(commands))) < 1e-12


def test_profile_equals_the_command_line_and_state_at_is_vectorised():
    p = waiter.profile(0.4, 0.3, 0.7, 0.4, 9.0)
    code, expected = cli("profile", "--distance", "0.4", "--velocity", "0.3", "--accel", "0.7", "--decel", "0.4", "--jerk", "9")
    assert code == 0 and p.summary == expected
    assert f"{p.duration:.5f}" == "1.98373"  # Table V
    times = np.linspace(-0.1, p.duration + 0.1, 1001)
    states = p.state_at(times)
    assert states.shape == (1001, 4) and states.dtype == np.float64
    for k in (0, 17, 500, 999, 1000):
        assert tuple(states[k]) == p.state_at(float(times[k]))
    assert states[0, 0] == 0 and abs(states[-1, 0] - 0.4) < 1e-15 and abs(states[-1, 1]) < 1e-15
    # velocity is the derivative of position (central differences)
    h = 1e-6
    mid = np.array([0.3, 0.9, 1.5])
    numeric = (p.state_at(mid + h)[:, 0] - p.state_at(mid - h)[:, 0]) / (2 * h)
    assert np.allclose(numeric, p.state_at(mid)[:, 1], rtol=0, atol=1e-8)
    assert waiter.profile(0.4, 0.3, 0.7, 0.4, 9.0, order=5).state_at(0.5).__len__() == 6


def test_fk_and_ik_equal_the_command_line():
    ready = [0, -0.785398, 0, -2.356194, 0, 1.570796, 0.785398]
    assert waiter.fk(ready) == cli("fk", "--q", ",".join(map(str, ready)))[1]
    assert waiter.ik((0.35, 0.1, 0.5)) == cli("ik", "--position", "0.35,0.1,0.5")[1]


def test_a_tilted_plan_equals_the_command_line():
    plan = waiter.plan(tilt=True, velocity=1.0, jerk=30.0)
    code, expected = cli("plan", "--tilt", "--velocity", "1.0", "--jerk", "30")
    assert code == 0 and plan.summary == expected
    tilt = plan.summary["tilt"]
    assert plan.duration <= 0.65 * tilt["level_duration"]
    assert plan.summary["profile"]["order"] == 5
    assert 0.1 < tilt["max_rad"] <= 0.35 + 1e-3


@pytest.mark.parametrize(
    "call, exception, text",
    [
        (lambda: waiter.plan(velocity=math.nan), ValueError, "velocity"),
        (lambda: waiter.plan(jerk=-9.0), ValueError, "jerk"),
        (lambda: waiter.plan(move=(1e300, 0)), ValueError, "1 km"),
        (lambda: waiter.plan(move=(1, 2, 3, 4)), ValueError, "move has 4 numbers: expected 2 or 3"),
        (lambda: waiter.plan(payload={"name": "x", "colour": "red"}), ValueError, "colour"),
        (lambda: waiter.plan(payload=42), TypeError, "payload"),
        (lambda: waiter.plan(method="fastest"), ValueError, "fastest"),
        (lambda: waiter.plan(move=(2, 0)), waiter.Infeasible, "segment 1 cannot be reached"),
        (lambda: waiter.plan(decel=1.2), waiter.Infeasible, "payload tips over"),
        (lambda: waiter.plan(payload="/nonexistent.json"), OSError, "/nonexistent.json"),
        (lambda: waiter.profile(0.4, 0.3, -0.7, 0.4, 9.0), ValueError, "accel is -0.7"),
        (lambda: waiter.profile(0.2, 0.8, 10, 15, 100, method="divide-and-concur"), waiter.Infeasible, "T12"),
        (lambda: waiter.profile(0.4, 0.3, 0.7, 0.4, 9.0).state_at("now"), TypeError, "t must be a number"),
        (lambda: waiter.fk([0.0] * 6), ValueError, "q has 6 numbers: expected 7"),
        (lambda: waiter.plan(tilt=True, max_tilt=0.0), ValueError, "max_tilt"),
        (lambda: waiter.plan(tilt=True, order=3), ValueError, "order"),
    ],
)
def test_bad_input_raises_the_right_exception(call, exception, text):
    with pytest.raises(exception, match=None) as info:
        call()
    assert text in str(info.value), str(info.value)


def test_errors_match_the_command_lines_exit_status():
    assert issubclass(waiter.Infeasible, Exception)
    code, failure = cli("plan", "--decel", "1.2")
    assert code == 3 and "payload tips over" in failure["error"]
    with pytest.raises(waiter.Infeasible) as info:
        waiter.plan(decel=1.2)
    assert failure["error"] in str(info.value)
