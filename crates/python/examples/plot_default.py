"""Plan the paper's default move (the plywood block, 0.4 m along base +y,
V = 0.3 m/s, J = 9 m/s^3) and plot the tray profile and the joint velocities.

    pip install ./crates/python matplotlib
    python crates/python/examples/plot_default.py plan.png
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import waiter  # noqa: E402

plan = waiter.plan()
summary = plan.summary
limits = summary["limits"]
print(f"{plan.ticks} ticks, {plan.duration:.3f} s, tipping usage {summary['verification']['balance']['max_tipping_usage']:.3f}")

# the tray's profile, evaluated in Rust on the whole time grid at once
profile = waiter.profile(0.4, 0.3, limits["speed_up"], limits["braking"], 9.0)
t = np.linspace(0.0, profile.duration, 2001)
states = profile.state_at(t)

fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
axes[0].plot(t, states[:, 1], label="tray velocity [m/s]")
axes[0].plot(t, states[:, 2], label="tray acceleration [m/s^2]")
axes[0].axhline(limits["speed_up"], color="k", lw=0.8, ls="--", label="speed-up limit")
axes[0].axhline(-limits["braking"], color="k", lw=0.8, ls=":", label="braking limit")
axes[0].legend(loc="upper right")
axes[1].plot(t, states[:, 3], color="tab:red", label="tray jerk [m/s^3]")
axes[1].legend(loc="upper right")
for i, name in enumerate(plan.joint_names):
    axes[2].plot(plan.t, plan.dq[:, i], label=name)
axes[2].set_xlabel("t [s]")
axes[2].set_ylabel("dq [rad/s]")
axes[2].legend(loc="upper right", fontsize=7, ncol=2)
fig.tight_layout()
out = sys.argv[1] if len(sys.argv) > 1 else "plan.png"
fig.savefig(out, dpi=100)
print(f"wrote {out}")
