"""Type stub of sparky._core, the C module over libsparky (private)."""

from collections.abc import Sequence
from typing import Any

import numpy as np

KIND_STATE: int
KIND_RANGE: int
KIND_ENVELOPE: int
KIND_PUSH_PULL: int
KIND_RESIDUALS: int
FLAG_COUNT: int
FLAGS_INVALID: int
FLAG_INPUT: int
FLAG_INFEASIBLE: int
MODE_COUNT: int
VALUE_MAX: float
VALUE_MIN: float
TRIG_MAX_RAD: float
SIN_THETA_MIN: float
LIB_VERSION: str

_Array = np.ndarray[Any, Any]

class Model:
    def __init__(self, values: Sequence[float], single: bool) -> None: ...
    @property
    def check_bits(self) -> int: ...
    @property
    def first_error(self) -> int: ...
    @property
    def single(self) -> bool: ...

def forward(model: Model, theta: _Array, phi: _Array, torque: _Array, direction: int, mode: int,
            out: _Array) -> int: ...
def inverse(model: Model, theta: _Array, phi: _Array, accel: _Array, direction: int, mode: int,
            out: _Array) -> int: ...
def torque_range(model: Model, theta: _Array, phi: _Array, direction: int, mode: int,
                 out: _Array) -> int: ...
def envelope(model: Model, theta: _Array, phi: _Array, direction: int, mode: int,
             out: _Array) -> int: ...
def push_pull(model: Model, theta: _Array, phi: _Array, out: _Array) -> int: ...
def residuals(model: Model, theta: _Array, phi: _Array, torque: _Array, state: _Array,
              direction: int, out: _Array) -> None: ...
def fields(kind: int, single: bool) -> tuple[list[tuple[str, str, int]], int]: ...
def inverse_layout(single: bool) -> tuple[int, int, int]: ...
def error_name(code: int, single: bool = ...) -> str: ...
def flag_name(bit: int) -> str | None: ...
def mode_name(mode: int) -> str | None: ...
