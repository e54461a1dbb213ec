"""D*+ risk-aware path planning on numpy occupancy grids.

A thin layer over dsp's C++ core (the module ``dsp._dsp``)::

    import numpy as np
    import dsp

    states = np.zeros((64, 64), dtype=np.uint8)   # states[y, x]: dsp.FREE, UNKNOWN, OCCUPIED
    states[20:40, 30] = dsp.OCCUPIED
    planner = dsp.Planner(dsp.Grid(states, resolution=0.05))
    result = planner.plan((2, 2), (60, 60))
    print(result.status, result.cost, result.cells[:3])

``help(dsp.Grid)``, ``help(dsp.Planner)`` and ``help(dsp.Result)`` describe the API; the cost
model and the incremental contract are those of the C++ library (README.md).
"""

from ._dsp import (
    FREE,
    OCCUPIED,
    STATUSES,
    UNKNOWN,
    Grid,
    Planner,
    Result,
    __version__,
    read_map,
)

__all__ = [
    "FREE",
    "UNKNOWN",
    "OCCUPIED",
    "STATUSES",
    "Grid",
    "Planner",
    "Result",
    "read_map",
    "__version__",
]
