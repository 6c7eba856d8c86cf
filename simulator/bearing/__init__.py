"""Axlebox double-row tapered roller bearing with raceway defects (design §5).

- ``geometry``: the bearing's dimensions and its kinematic (fault) frequencies.
- ``defects``: localized outer- and inner-raceway defects and their packed table.
- ``tapered_roller``: the compiled axlebox–journal force law ``bearing_force``.
- ``load_zone``: static solve of the roller load distribution under a radial load.
- ``test_rig``: a compiled single-axlebox rig integrated with Zhai's explicit method.
"""
