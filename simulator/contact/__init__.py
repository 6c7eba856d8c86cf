"""Wheel–rail contact: Hertz normal force, creep forces, wheel profile geometry."""
