"""Type stubs of the `waiter` module (SI units and radians throughout)."""

from os import PathLike
from typing import Any, Dict, Literal, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

Point = Union[Tuple[float, float], Tuple[float, float, float], Sequence[float]]
PayloadSpec = Union[None, str, "PathLike[str]", Mapping[str, Any]]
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
    def state_at(self, t: float) -> Tuple[float, ...]:
        """Every layer at t (m, m/s, m/s^2, ...), position first."""
    @overload
    def state_at(self, t: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """Shape (n, order + 1) for t of shape (n,)."""

def plan(
    move: Optional[Point] = None,
    via: Optional[Sequence[Point]] = None,
    blend: float = 0.03,
    payload: PayloadSpec = None,
    velocity: float = 0.3,
    jerk: float = 9.0,
    accel: Optional[float] = None,
    decel: Optional[float] = None,
    margin: Optional[float] = None,
    order: Optional[int] = None,
    method: Method = "minimum-time",
    effort_weight: Optional[float] = None,
    payload_yaw: float = 0.0,
    start: Optional[Sequence[float]] = None,
    max_start_tilt: float = 0.001,
    fit: bool = False,
    tilt: bool = False,
    max_tilt: float = 0.35,
) -> Plan:
    """Plan, generate and verify a tray move (as `waiter plan`); `tilt`
    tilts the tray to cancel the inertial load (as `--tilt`, up to
    `max_tilt` rad; `order` defaults to 5 then, else 3). Raises
    ValueError, Infeasible or OSError."""

def profile(
    distance: float,
    velocity: float,
    accel: float,
    decel: float,
    jerk: float,
    order: int = 3,
    method: Method = "minimum-time",
    effort_weight: Optional[float] = None,
) -> Profile:
    """The minimum-time rest-to-rest profile (m, m/s, m/s^2, m/s^3)."""

def stability(payload: PayloadSpec = None, direction: Tuple[float, float] = (1.0, 0.0), margin: Optional[float] = None) -> Dict[str, Any]:
    """Equal to `waiter stability --json`."""

def fk(q: Sequence[float]) -> Dict[str, Any]:
    """Equal to `waiter fk --json`."""

def ik(position: Tuple[float, float, float], rpy: Optional[Tuple[float, float, float]] = None, seed: Optional[Sequence[float]] = None) -> Dict[str, Any]:
    """Equal to `waiter ik --json`."""

def _rust_profile_seconds(rounds: int, distance: float, velocity: float, accel: float, decel: float, jerk: float) -> float: ...
def _rust_plan_seconds(rounds: int) -> float: ...
