"""Fleet files shipped with axlewatch (package data), loaded by name with
``simulator.worker.fleet.load_fleet("demo")``."""
