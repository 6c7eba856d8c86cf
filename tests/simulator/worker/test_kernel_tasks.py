"""The compile tasks compile the kernels a simulation runs, for the types it passes them: a
simulation after the tasks compiles no second specialisation of any of them (else the
processes compiling together would compile that kernel twice on a cold start)."""

from __future__ import annotations

import json
import subprocess
import sys

SCRIPT = """
import json
from simulator.run import Simulation
from simulator.scenario import Scenario
from simulator.worker.kernel_tasks import kernel_tasks
tasks = kernel_tasks()
for task in tasks:
    task.compile()
Simulation(Scenario()).advance(0.01)
print(json.dumps({t.name: [str(s) for s in t.kernel.signatures] for t in tasks}))
"""


def test_a_simulation_runs_the_kernels_the_tasks_compiled() -> None:
    # in a fresh process: other tests may have compiled these kernels for other types
    result = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=900, check=True
    )
    signatures = json.loads(result.stdout.strip().splitlines()[-1])
    assert len(signatures) == 12
    assert {name: len(sigs) for name, sigs in signatures.items() if len(sigs) != 1} == {}
