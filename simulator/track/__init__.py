"""Flexible slab track: modal rails, slabs on CA mortar, and the irregularity of the line."""
