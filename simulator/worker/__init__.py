"""The simulator worker: simulated trains as virtual on-board units of a backend.

``axlewatch worker FLEET`` (``axlewatch/cli/worker.py``) reads a fleet file, registers its
trains through the REST API, simulates them in processes and posts every axlebox window,
never losing one. One module per concept:

- ``fleet``: the fleet file (TOML/JSON) and its validation, in SI units.
- ``schedule``: speed profile, defect growth and planned windows as functions of run time.
- ``assets``: backend ids of the simulated axleboxes and the registration bodies.
- ``car_simulation``: one car of a train driven through its planned windows.
- ``production``: the simulation processes filling the on-disk queues.
- ``kernel_lock``: the processes compile the kernels together, each once, two at a time.
- ``kernel_tasks``: the kernels as compile tasks, with example arguments of their types.
- ``disk_queue``: the bounded, crash-safe FIFO of windows on disk.
- ``delivery``: the HTTP client (binary windows, retries with backoff, idempotent re-sends).
- ``sender``: delivery of one car's queue, paced, with the two-step stop.
- ``pacing``: the run clock (real time, or the whole run placed in the past with --fast).
- ``run_state``: resuming a real-time run after a restart.
- ``progress``: counters and the progress line.
- ``runner``: one run from registration to a clean stop.
"""
