"""The motor car: bodies and their DOF (with the transmissions and housing modes), suspensions."""
