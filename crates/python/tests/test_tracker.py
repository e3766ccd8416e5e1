"""waiter.Tracker: the closed loop from Python, against `waiter track` (the
Rust tracker behind the command line) on the same measurements."""

import json
import subprocess

import numpy as np
import pytest

import waiter
from test_waiter import binary


@pytest.fixture(scope="module")
def plan():
    return waiter.plan()


def ideal_loop(tracker, plan, ticks, bump=None):
    """An ideal velocity-controlled arm: each command integrated over the
    period; `bump` = (tick, joint, angle)."""
    q = plan.q[0].copy()
    measured, commands = [], []
    for k in range(ticks):
        if bump and k == bump[0]:
            q[bump[1]] += bump[2]
        measured.append(q.copy())
        dq = tracker.step(k * plan.period, q)
        assert dq.shape == (7,) and dq.dtype == np.float64
        commands.append(dq.copy())
        q += dq * plan.period
    return np.array(measured), np.array(commands)


def test_the_tracker_is_the_command_lines(plan):
    ticks = len(plan.t) + 300
    measured, commands = ideal_loop(waiter.Tracker(plan), plan, ticks, bump=(900, 3, 0.01))
    lines = "".join(
        json.dumps({"t": k * plan.period, "q": list(map(float, q))}) + "\n"
        for k, q in enumerate(measured)
    )
    out = subprocess.run(
        [binary(), "track"], input=lines, capture_output=True, text=True, check=True
    )
    answers = [json.loads(line) for line in out.stdout.splitlines()]
    assert len(answers) == ticks
    rust = np.array([a["dq"] for a in answers])
    # the same tracker: to the last digits (JSON round-trips f64)
    assert np.max(np.abs(rust - commands)) < 1e-12
    assert answers[-1]["done"] is True


def test_an_ideal_arm_follows_the_plan_and_ends_done(plan):
    tracker = waiter.Tracker(plan)
    assert tracker.status is None and not tracker.done
    measured, commands = ideal_loop(tracker, plan, len(plan.t) + 200)
    assert tracker.done
    # measured on the plan, it commands the plan
    n = len(plan.t)
    assert np.max(np.abs(commands[:n] - plan.dq)) < 2e-3
    status = tracker.status
    assert status["filter"]["admitted"] is True
    assert status["position_error"] < 1e-3
    assert "done=True" in repr(tracker)


def test_implausible_measurements_are_value_errors_and_brake_answers(plan):
    tracker = waiter.Tracker(plan)
    q = plan.q[0].copy()
    for k in range(800):
        dq = tracker.step(k * plan.period, q)
        q += dq * plan.period
    t = 800 * plan.period
    with pytest.raises(ValueError, match="after the last good measurement"):
        tracker.step(t - 0.3, q)
    with pytest.raises(ValueError, match="outside joint 1"):
        tracker.step(t, [1e300, *q[1:]])
    with pytest.raises(ValueError, match="q has 6"):
        tracker.step(t, q[:6])
    with pytest.raises(TypeError):
        tracker.step("now", q)
    moving = np.abs(tracker.step(t, q)).max()
    braking = tracker.brake()
    assert braking.shape == (7,)
    # braking: every joint slower than the last command
    assert np.abs(braking).max() < moving


def test_stop_and_retarget(plan):
    tracker = waiter.Tracker(plan)
    q = plan.q[0].copy()
    for k in range(1000):
        if k == 700:
            stop = tracker.stop(k * plan.period)
            assert stop["duration"] > 0.1 and stop["distance"] > 0.01
        dq = tracker.step(k * plan.period, q)
        q += dq * plan.period
    # at rest: a target the arm cannot reach is refused, the motion unchanged
    # (named as given, from the tray's start, as `waiter track` names it)
    with pytest.raises(waiter.Infeasible, match=r"point \[0, 0.9, 0\] refused"):
        tracker.retarget(1000 * plan.period, [0.0, 0.9, 0.0])
    move = tracker.retarget(1000 * plan.period, [0.0, 0.05])
    assert move["duration"] > 0.1
    # moving along +y: a point off that line is refused, named as given
    with pytest.raises(ValueError, match=r"point is \[0.05, 0.05, 0\], 50.0 mm off the line"):
        tracker.retarget(1001 * plan.period, [0.05, 0.05])
    with pytest.raises(ValueError):
        tracker.retarget(1000 * plan.period, [0.0])


def test_only_a_plan_is_tracked():
    with pytest.raises(TypeError, match="waiter.Plan"):
        waiter.Tracker({"move": [0, 0.4]})


def test_a_stop_at_a_stale_or_future_time_is_refused(plan):
    tracker = waiter.Tracker(plan)
    q = plan.q[0].copy()
    for k in range(801):
        q += tracker.step(k * plan.period, q) * plan.period
    for t in (-5, 0.1, 0.5, 1e9):
        with pytest.raises(ValueError, match="next tick"):
            tracker.stop(t)
    # the same tick again, braked, then the next one: no lockout
    with pytest.raises(ValueError):
        tracker.step(800 * plan.period, q)
    q += tracker.brake() * plan.period
    q += tracker.step(801 * plan.period, q) * plan.period
    assert tracker.stop(802 * plan.period)["duration"] > 0.1


def test_a_tilting_plan_is_tracked_when_planned_for_it():
    # at the joints' full share the fastest tilting plan binds a joint above
    # the 90% a tracker needs: refused, naming the way to plan for it
    fast = waiter.plan(tilt=True, velocity=1.0, jerk=30.0)
    usage = fast.summary["verification"]["joint_limit_usage"]
    most = max(max(usage[k]) for k in ("velocity", "acceleration", "jerk"))
    assert most > 0.9
    with pytest.raises(ValueError, match="tracked=True"):
        waiter.Tracker(fast)
    tracked = waiter.plan(tilt=True, velocity=1.0, jerk=30.0, tracked=True)
    usage = tracked.summary["verification"]["joint_limit_usage"]
    assert max(max(usage[k]) for k in ("velocity", "acceleration", "jerk")) <= 0.9 + 1e-9
    # the plan `waiter track --tilt` tracks: the same commands
    measured, commands = ideal_loop(waiter.Tracker(tracked), tracked, len(tracked.t) + 200)
    lines = "".join(
        json.dumps({"t": k * tracked.period, "q": list(map(float, q))}) + "\n"
        for k, q in enumerate(measured)
    )
    out = subprocess.run(
        [binary(), "track", "--tilt", "--velocity", "1", "--jerk", "30"],
        input=lines, capture_output=True, text=True, check=True,
    )
    rust = np.array([json.loads(line)["dq"] for line in out.stdout.splitlines()])
    assert np.max(np.abs(rust - commands)) < 1e-12
    # pickled, it plans again for the tracker
    import pickle
    assert pickle.loads(pickle.dumps(tracked)).summary == tracked.summary


def lagging_loop(tracker, plan, ticks, lag, bump):
    """A velocity-controlled arm that reaches each command through a
    first-order lag `lag` (s) after one period; `bump` = (tick, joint,
    angle)."""
    q = plan.q[0].copy()
    velocity, pending = np.zeros(7), np.zeros(7)
    measured, commands = [], []
    for k in range(ticks):
        if k == bump[0]:
            q[bump[1]] += bump[2]
        measured.append(q.copy())
        dq = tracker.step(k * plan.period, q)
        commands.append(dq.copy())
        velocity += (pending - velocity) * (plan.period / lag)
        pending = dq.copy()
        q += velocity * plan.period
    return np.array(measured), np.array(commands)


def test_the_arms_lag_is_led_as_the_command_line_leads_it(plan):
    lag = 0.02
    measured, led = lagging_loop(
        waiter.Tracker(plan, arm_lag=lag), plan, len(plan.t) + 300, lag, (900, 3, 0.01)
    )
    unled, _ = lagging_loop(waiter.Tracker(plan), plan, len(plan.t) + 300, lag, (900, 3, 0.01))
    # led, the lagging arm keeps to the plan's joints before the bump; not
    # led, it trails them until the correction catches up
    behind = lambda q: np.max(np.abs(q[:800] - plan.q[:800]))
    assert behind(measured) < 0.5 * behind(unled)
    lines = "".join(
        json.dumps({"t": k * plan.period, "q": list(map(float, q))}) + "\n"
        for k, q in enumerate(measured)
    )
    out = subprocess.run(
        [binary(), "track", "--arm-lag", str(lag)],
        input=lines, capture_output=True, text=True, check=True,
    )
    rust = np.array([json.loads(line)["dq"] for line in out.stdout.splitlines()])
    assert np.max(np.abs(rust - led)) < 1e-12
    # a tilting plan delays its reference by the lag instead (no lead): the
    # lagging arm then follows the plan's joints that long ago, where the
    # feedback compared with now chases the lag
    tilted = waiter.plan(tilt=True, tracked=True)
    ticks = len(tilted.t) + 300
    given = waiter.Tracker(tilted, arm_lag=lag)
    delayed, _ = lagging_loop(given, tilted, ticks, lag, (10**9, 0, 0))
    chased, _ = lagging_loop(waiter.Tracker(tilted), tilted, ticks, lag, (10**9, 0, 0))
    late = int(round(lag / tilted.period))
    n = len(tilted.t) - late
    behind = lambda q: np.max(np.abs(q[late:len(tilted.t)] - tilted.q[:n]))
    assert behind(delayed) < 0.5 * behind(chased)
    assert given.done
    for bad in (-0.01, float("nan"), 2.0):
        with pytest.raises(ValueError, match="arm_lag"):
            waiter.Tracker(plan, arm_lag=bad)


def test_a_stop_the_tracker_makes_itself_is_said(plan):
    tracker = waiter.Tracker(plan)
    assert tracker.stopped_itself is None
    q = plan.q[0].copy()
    for k in range(600):
        q += tracker.step(k * plan.period, q) * plan.period
    assert tracker.stopped_itself is None
    assert tracker.status["stopped_itself"] is None
    # a measurement 0.3 s behind is refused; its braking answer stops the
    # motion, and the tracker says why
    with pytest.raises(ValueError):
        tracker.step(300 * plan.period, q)
    q += tracker.brake() * plan.period
    assert "refused" in tracker.stopped_itself
    for k in range(601, 1400):
        q += tracker.step(k * plan.period, q) * plan.period
    assert tracker.status["stopped_itself"] == tracker.stopped_itself
    # at rest short of the plan's end
    assert np.max(np.abs(q - plan.q[-1])) > 0.01


def test_arm_lag_is_a_number_and_is_shown():
    plan = waiter.plan()
    with pytest.raises(TypeError, match="arm_lag"):
        waiter.Tracker(plan, arm_lag=True)
    with pytest.raises(TypeError, match="arm_lag"):
        waiter.Tracker(plan, arm_lag="0.02")
    assert "arm_lag=0.02" in repr(waiter.Tracker(plan, arm_lag=0.02))
    assert "arm_lag=0" in repr(waiter.Tracker(plan))


def test_a_fresh_tracker_pickles_and_copies_a_stepped_one_says_why_not(plan):
    import copy
    import pickle

    tracker = waiter.Tracker(plan, arm_lag=0.02)
    again = pickle.loads(pickle.dumps(tracker))
    assert isinstance(again, waiter.Tracker) and "arm_lag=0.02" in repr(again)
    # the same loop, to the bit, as the original and a deep copy
    copied = copy.deepcopy(tracker)
    ours, _ = ideal_loop(tracker, plan, 400, bump=(200, 1, 0.01))
    theirs, _ = ideal_loop(again, plan, 400, bump=(200, 1, 0.01))
    copies, _ = ideal_loop(copied, plan, 400, bump=(200, 1, 0.01))
    assert np.array_equal(ours, theirs) and np.array_equal(ours, copies)
    # after a step its state is live: refused, not restarted
    for stepped in (tracker, again):
        with pytest.raises(TypeError, match="live state"):
            pickle.dumps(stepped)
        with pytest.raises(TypeError, match="pickle its plan"):
            copy.copy(stepped)
    # a stop or re-target asked of a fresh one counts as a step
    stopped = waiter.Tracker(plan)
    stopped.stop(0.0)
    with pytest.raises(TypeError, match="live state"):
        pickle.dumps(stopped)
