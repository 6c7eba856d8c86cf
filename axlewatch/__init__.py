"""axlewatch: condition monitoring of railway axlebox bearings.

The distribution holds three parts beside this glue package: ``simulator`` (the
vehicle–track–bearing dynamic model), ``backend`` (the FastAPI service and the
``backend.detection`` library) and ``dashboard`` (the Dash app). This package holds
what they share: the settings, the logging set-up and the ``axlewatch`` command line.
"""

__version__ = "0.1.0"
