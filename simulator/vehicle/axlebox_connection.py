"""The axlebox–journal connection of part 1: a linear spring–damper.

Same compiled signature as ``simulator.bearing.tapered_roller.bearing_force`` so the
tapered-roller bearing replaces it by one import:
    F = K·u + C·u̇ (diagonal: radial K, C in x and z, axial in y),
u = journal − axlebox displacement; F is the force on the axlebox by the journal (N).

``params`` layout: [K_radial N/m, K_axial N/m, C_radial N·s/m, C_axial N·s/m].
``defects`` is ignored (a linear connection has no raceway); roller loads are zero.
"""

from __future__ import annotations

import numba
import numpy as np

from simulator.parameters import AxleboxConnection

K_RADIAL, K_AXIAL, C_RADIAL, C_AXIAL = range(4)


def pack_params(connection: AxleboxConnection) -> np.ndarray:
    """Packed float64 parameters for ``bearing_force``."""
    return np.array(
        [
            connection.stiffness_radial_n_m,
            connection.stiffness_axial_n_m,
            connection.damping_radial_n_s_m,
            connection.damping_axial_n_s_m,
        ]
    )


@numba.njit(cache=True)
def bearing_force(
    params,
    defects,
    rel_disp,
    rel_vel,
    shaft_angle_rad,
    shaft_rate_rad_s,
    out_force,
    out_roller_loads,
):
    """out_force = K·u + C·u̇ on the axlebox; out_roller_loads = 0."""
    out_force[0] = params[K_RADIAL] * rel_disp[0] + params[C_RADIAL] * rel_vel[0]
    out_force[1] = params[K_AXIAL] * rel_disp[1] + params[C_AXIAL] * rel_vel[1]
    out_force[2] = params[K_RADIAL] * rel_disp[2] + params[C_RADIAL] * rel_vel[2]
    out_roller_loads[:, :] = 0.0
