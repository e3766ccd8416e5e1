"""The cost of the Python door: `waiter.profile(...)` and `waiter.plan()`
from Python against the same work timed inside Rust (targets: at most 5 us
of overhead per profile, the plan within 1.2x of the Rust pipeline).

    python crates/python/examples/overhead.py
"""

import time

import waiter

ARGS = (0.4, 0.3, 0.7, 0.4, 9.0)


def per_call(f, rounds):
    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(rounds):
            f()
        best = min(best, (time.perf_counter() - start) / rounds)
    return best


rust_profile = min(waiter._rust_profile_seconds(20000, *ARGS) for _ in range(5))
python_profile = per_call(lambda: waiter.profile(*ARGS), 20000)
print(
    f"profile: Python {python_profile * 1e6:.2f} us, Rust {rust_profile * 1e6:.2f} us, "
    f"overhead {(python_profile - rust_profile) * 1e6:.2f} us (target <= 5 us)"
)
rust_plan = min(waiter._rust_plan_seconds(20) for _ in range(3))
python_plan = per_call(waiter.plan, 20)
print(
    f"plan: Python {python_plan * 1e3:.3f} ms, Rust {rust_plan * 1e3:.3f} ms, "
    f"ratio {python_plan / rust_plan:.3f} (target <= 1.2)"
)
