"""Queue-mode test helpers: a fresh Redis Stream per test, and `axlewatch process` workers."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import redis

from backend.services.stream import WindowStream
from tests.live_backend import REPO_ROOT

TEST_REDIS_URL = os.environ.get("AXLEWATCH_TEST_REDIS_URL", "redis://127.0.0.1:6379/15")


@pytest.fixture
def stream() -> Iterator[WindowStream]:
    """A stream and group with a random name on the test Redis, deleted afterwards. Skips
    when Redis is unreachable, except under CI (``CI=true``), where it fails."""
    name = f"axlewatch-test:{uuid.uuid4().hex[:12]}"
    window_stream = WindowStream.connect(TEST_REDIS_URL, name, "workers")
    try:
        window_stream.client.ping()
    except redis.RedisError as exc:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"Redis at {TEST_REDIS_URL} unreachable under CI: {exc}")
        pytest.skip(f"Redis at {TEST_REDIS_URL} unreachable: {exc}")
    yield window_stream
    window_stream.delete()
    window_stream.client.close()


def queue_env(stream: WindowStream, claim_idle_s: float = 30.0) -> dict[str, str]:
    """Environment of a backend or worker in queue mode on ``stream``."""
    return {
        "AXLEWATCH_PROCESSING": "queue",
        "AXLEWATCH_REDIS_URL": TEST_REDIS_URL,
        "AXLEWATCH_QUEUE_STREAM": stream.stream,
        "AXLEWATCH_QUEUE_GROUP": stream.group,
        "AXLEWATCH_QUEUE_CLAIM_IDLE_S": str(claim_idle_s),
    }


class WorkerProcess:
    """``axlewatch process`` in a subprocess (own process group, so it can be killed)."""

    def __init__(
        self, database_url: str, data_dir: Path, env: dict[str, str], name: str, batch: int = 8
    ) -> None:
        base = {k: v for k, v in os.environ.items() if not k.startswith("AXLEWATCH_")}
        base.update(
            AXLEWATCH_DATABASE_URL=database_url,
            AXLEWATCH_DATA_DIR=str(data_dir),
            AXLEWATCH_LOG_LEVEL="INFO",
            PYTHONPATH=str(REPO_ROOT),
            **env,
        )
        self.log = data_dir / f"process-{name}.log"
        command = [sys.executable, "-m", "axlewatch", "process", "--consumer", name]
        command += ["--batch", str(batch), "--block-ms", "200"]
        with self.log.open("ab") as log:
            self.process = subprocess.Popen(
                command, env=base, cwd=data_dir, stdout=log, stderr=log, start_new_session=True
            )

    def kill(self) -> None:
        os.killpg(self.process.pid, signal.SIGKILL)
        self.process.wait(timeout=10)

    def stop(self, timeout_s: float = 15.0) -> int:
        """SIGTERM; returns the exit code."""
        if self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGTERM)
            try:
                self.process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.kill()
        return int(self.process.returncode)


def wait_until(condition: Callable[[], bool], timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
