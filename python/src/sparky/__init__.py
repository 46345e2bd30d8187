"""sparky: the dynamics of Sparky, a two-wheeled balancing robot pushing boxes.

libsparky (the project's C library) from numpy.  Every function broadcasts
its array inputs together and returns a numpy record array whose fields are
the columns of the ``sparky-dyn`` CLI (SI units: kg, m, s, N, N*m, rad):

- :func:`forward` -- the state a torque gives (acceleration, the eight
  internal forces, centre of pressure, flags, feasibility, every margin);
- :func:`inverse` -- the torque for an acceleration, and its state;
- :func:`torque_range` -- the feasible torques and what bounds them;
- :func:`envelope` -- the best feasible acceleration and its torque;
- :func:`push_pull` -- the three contact strategies compared;
- :func:`residuals` -- the nine balances of any state, a checker;
- :class:`Params` -- a checked parameter set (the default Sparky, a
  parameter file, or a mapping), as the CLI reads them.

``dtype=np.float32`` computes with libsparky_f32, as the robot's
microcontroller does.  Bad input raises ValueError with the library's words;
a violated constraint is a result (its flag bit, a negative margin,
feasible False), never an exception.  ``sparky.can`` talks to the motor
controller over CAN (python-can, cantools).

The model is docs/model.md of the source tree; the C header
lib/include/sparky/sparky.h is the reference of every quantity.
"""

from . import _core
from ._api import (
    DIRECTIONS,
    FLAG_INFEASIBLE,
    FLAG_INPUT,
    FLAGS,
    FLAGS_INVALID,
    MODES,
    STRATEGIES,
    envelope,
    flag_names,
    forward,
    inverse,
    push_pull,
    residuals,
    torque_range,
)
from ._params import KEYS, UNITS, Params, default_path, load_file

__version__: str = _core.LIB_VERSION

__all__ = [
    "DIRECTIONS", "FLAGS", "FLAGS_INVALID", "FLAG_INFEASIBLE", "FLAG_INPUT", "KEYS", "MODES",
    "STRATEGIES", "UNITS", "Params", "default_path", "envelope", "flag_names", "forward",
    "inverse", "load_file", "push_pull", "residuals", "torque_range", "__version__",
]
