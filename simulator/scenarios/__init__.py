"""Named example scenarios (package data): load them with ``load_scenario(name)``."""
