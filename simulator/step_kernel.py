"""How the kernels of the time step compile: ``numba.njit`` without reference counting.

With numba's reference counting (NRT) on, a compiled function counts every array argument
up on entry and down on return, one locked increment each; for the ``Model`` tuple (69
arrays) and the ``Scratch`` (15) that was about 150 per call of a force kernel, 2–3 µs of the
car's 11 µs per step Δt (session 9, ``docs/performance.md``). Off (``_nrt=False``), the
kernels pass arrays as plain views. Such a kernel must not allocate (numba refuses to compile
an allocation without NRT): its work arrays come from ``forces.make_scratch``.
"""

from __future__ import annotations

from typing import Any

import numba


def step_kernel(*, fastmath: bool = False, inline: str = "never") -> Any:
    """``numba.njit(cache=True, _nrt=False, fastmath=…, inline=…)``, as a decorator."""
    options: dict[str, Any] = {"cache": True, "fastmath": fastmath, "inline": inline}
    options["_nrt"] = False
    return numba.njit(**options)
