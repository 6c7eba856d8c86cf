"""Force laws of the traction–gear transmission (design §2, §8), compiled pure functions.

- ``gear_mesh``: helical gear pair, time-varying mesh stiffness, mesh damping, backlash.
- ``coupling``: flexible coupling torsion between motor rotor and pinion.
- ``mounts``: three-axis spring–dampers (motor mounts, gearbox hanger, gearbox and
  pinion bearings).
- ``motor_torque``: traction motor torque, constant or holding a set speed against the
  running resistance.
"""
