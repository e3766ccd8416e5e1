"""Type stubs of the `waiter` module (SI units and radians throughout)."""

from os import PathLike
from typing import Any, Dict, Literal, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[Sequence[float], npt.ArrayLike]
Number = Union[int, float, np.floating, np.integer, npt.NDArray[Any]]
Point = Union[Tuple[float, float], Tuple[float, float, float], ArrayLike]
PayloadSpec = Union[None, str, "PathLike[str]", Mapping[str, Any]]
# a tray file (path) or its JSON as a dict (docs/cli.md, "Tray files")
TraySpec = Union[None, str, "PathLike[str]", Mapping[str, Any]]
Method = Literal["minimum-time", "divide-and-concur", "optimize"]

class Infeasible(Exception):
    """Valid but not safely possible (the command line's exit status 3)."""

class Plan:
    """A planned, verified tray move or path at 1 kHz."""

    @property
    def duration(self) -> float:
        """Time of the last command (s)."""
    @property
    def ticks(self) -> int:
        """Number of commands."""
    @property
    def period(self) -> float:
        """Control period (s)."""
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def t(self) -> npt.NDArray[np.float64]:
        """Command times (s), shape (ticks,)."""
    @property
    def q(self) -> npt.NDArray[np.float64]:
        """Joint positions each command starts from (rad), shape (ticks, 7)."""
    @property
    def dq(self) -> npt.NDArray[np.float64]:
        """Joint-velocity commands (rad/s), shape (ticks, 7)."""
    @property
    def summary(self) -> Dict[str, Any]:
        """Equal to `waiter plan --json`."""
    def write(self, path: Union[str, "PathLike[str]"], format: Literal["csv", "jsonl", "ros-json"] = "csv") -> None:
        """Write the stream atomically."""
    def __eq__(self, other: object) -> bool:
        """The same stream and summary."""
    def __reduce__(self) -> Any:
        """Pickles as its arguments (planned again when unpickled: equal)."""

class Profile:
    """A minimum-time rest-to-rest s-curve."""

    @property
    def duration(self) -> float:
        """Total duration (s)."""
    @property
    def order(self) -> int: ...
    @property
    def durations(self) -> list[float]:
        """The 2^n - 1 segment durations (s)."""
    @property
    def summary(self) -> Dict[str, Any]:
        """Equal to `waiter profile --json`."""
    @overload
    def state_at(self, t: Number) -> Tuple[float, ...]:
        """Every layer at t (m, m/s, m/s^2, ...), position first; at rest
        (every derivative 0) before 0 and from the duration on."""
    @overload
    def state_at(self, t: ArrayLike) -> npt.NDArray[np.float64]:
        """Shape (n, order + 1) for n times."""
    def __eq__(self, other: object) -> bool: ...

def plan(
    move: Optional[Point] = None,
    via: Optional[Sequence[Point]] = None,
    blend: Number = 0.03,
    payload: PayloadSpec = None,
    velocity: Number = 0.3,
    jerk: Number = 9.0,
    accel: Optional[Number] = None,
    decel: Optional[Number] = None,
    margin: Optional[Number] = None,
    order: Optional[int] = None,
    method: Method = "minimum-time",
    effort_weight: Optional[Number] = None,
    payload_yaw: Number = 0.0,
    start: Optional[ArrayLike] = None,
    max_start_tilt: Number = 0.001,
    fit: bool = False,
    tilt: bool = False,
    max_tilt: Number = 0.35,
    friction: Optional[Number] = None,
    tray: TraySpec = None,
    tracked: bool = False,
) -> Plan:
    """Plan, generate and verify a tray move (as `waiter plan`); `tilt`
    tilts the tray to cancel the inertial load (as `--tilt`, up to
    `max_tilt` rad; `order` defaults to 5 then, else 3); `friction`
    overrides the payload's. Every argument is checked, used or not.
    Raises TypeError, ValueError, Infeasible or OSError; Ctrl-C
    interrupts it."""

def profile(
    distance: Number,
    velocity: Number,
    accel: Number,
    decel: Number,
    jerk: Number,
    order: int = 3,
    method: Method = "minimum-time",
    effort_weight: Optional[float] = None,
) -> Profile:
    """The minimum-time rest-to-rest profile (m, m/s, m/s^2, m/s^3)."""

def stability(payload: PayloadSpec = None, direction: ArrayLike = (1.0, 0.0), margin: Optional[Number] = None, tray: TraySpec = None) -> Dict[str, Any]:
    """Equal to `waiter stability --json` (`--tray` with `tray`)."""

def fk(q: ArrayLike) -> Dict[str, Any]:
    """Equal to `waiter fk --json`; q within the joint limits (ValueError otherwise)."""

def ik(position: ArrayLike, rpy: Optional[ArrayLike] = None, seed: Optional[ArrayLike] = None) -> Dict[str, Any]:
    """Equal to `waiter ik --json`; a target out of reach raises Infeasible."""

def joint_limits() -> list[Dict[str, Any]]:
    """The Panda's joint limits: name, lower, upper, velocity, acceleration, jerk."""

def _rust_profile_seconds(rounds: int, distance: float, velocity: float, accel: float, decel: float, jerk: float) -> float: ...
def _rust_plan_seconds(rounds: int) -> float: ...

class Tracker:
    """The closed loop of a Plan (the tracker of `waiter track`)."""

    def __init__(self, plan: Plan, arm_lag: float = 0.0) -> None: ...
    def step(self, t: float, q: ArrayLike) -> npt.NDArray[np.float64]: ...
    def brake(self) -> npt.NDArray[np.float64]: ...
    def stop(self, t: float) -> dict[str, float]: ...
    def retarget(self, t: float, point: ArrayLike) -> dict[str, float]: ...
    @property
    def done(self) -> bool: ...
    @property
    def status(self) -> dict[str, Any] | None: ...
