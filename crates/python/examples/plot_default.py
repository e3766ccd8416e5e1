"""Plan the paper's default move (the plywood block, 0.4 m along base +y,
V = 0.3 m/s, J = 9 m/s^3) and plot the tray's profile, one quantity per
axis with its cap, and the joint velocities with their limits.

    pip install ./crates/python matplotlib
    python crates/python/examples/plot_default.py plan.png
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import waiter  # noqa: E402

VELOCITY, JERK = 0.3, 9.0


def figure(plan):
    """The figure of `plan` (a matplotlib Figure with five panels)."""
    summary = plan.summary
    limits = summary["limits"]
    # the tray's profile, evaluated in Rust on the whole time grid at once
    profile = waiter.profile(0.4, VELOCITY, limits["speed_up"], limits["braking"], JERK)
    t = np.linspace(0.0, profile.duration, 2001)
    states = profile.state_at(t)
    fig, axes = plt.subplots(5, 1, figsize=(8, 13), sharex=True)
    # the plan's own profile: the same caps give the same s-curve (its
    # duration, stretched to whole ticks, is the stream's)
    assert abs(profile.duration - summary["profile"]["duration"]) < 1e-12
    fig.suptitle(
        f"waiter: the paper's default move, profile {profile.duration:.3f} s, "
        f"stream {plan.duration:.3f} s at 1 kHz\n"
        f"(plywood block, tipping usage {summary['verification']['balance']['max_tipping_usage']:.3f})"
    )
    panels = [
        (states[:, 0], "tray position [m]", [(0.4, "end 0.4 m", "--")]),
        (states[:, 1], "tray velocity [m/s]", [(VELOCITY, f"velocity cap {VELOCITY} m/s", "--")]),
        (
            states[:, 2],
            "tray acceleration [m/s$^2$]",
            [
                (limits["speed_up"], f"speed-up limit {limits['speed_up']:.4f} m/s$^2$", "--"),
                (-limits["braking"], f"braking limit -{limits['braking']:.4f} m/s$^2$", ":"),
            ],
        ),
        (
            states[:, 3],
            "tray jerk [m/s$^3$]",
            [(JERK, f"jerk cap {JERK} m/s$^3$", "--"), (-JERK, f"jerk cap -{JERK} m/s$^3$", ":")],
        ),
    ]
    for axis, (values, label, caps) in zip(axes, panels):
        axis.plot(t, values, color="tab:blue", label=label.split(" [")[0])
        for value, text, style in caps:
            axis.axhline(value, color="k", lw=0.8, ls=style, label=text)
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
        axis.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    joints = waiter.joint_limits()
    colours = plt.cm.tab10(np.arange(len(joints)))
    for i, (joint, colour) in enumerate(zip(joints, colours)):
        axes[4].plot(plan.t, plan.dq[:, i], color=colour, label=joint["name"])
    # each joint's velocity limit (joints sharing a limit share its line)
    for limit in sorted({j["velocity"] for j in joints}):
        names = ", ".join(j["name"][-1] for j in joints if j["velocity"] == limit)
        for sign, style in ((1, "--"), (-1, ":")):
            axes[4].axhline(
                sign * limit, color="k", lw=0.8, ls=style,
                label=f"joint velocity limit {sign * limit:+.3f} rad/s (joints {names})",
            )
    axes[4].set_ylabel("joint velocity command [rad/s]")
    axes[4].set_xlabel("time t [s]")
    axes[4].grid(alpha=0.3)
    axes[4].legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    fig.tight_layout()
    return fig


if __name__ == "__main__":
    plan = waiter.plan()
    fig = figure(plan)
    out = sys.argv[1] if len(sys.argv) > 1 else "plan.png"
    fig.savefig(out, dpi=100, bbox_inches="tight")
    print(f"wrote {out}")
