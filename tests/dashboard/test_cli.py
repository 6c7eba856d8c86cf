"""`axlewatch dashboard` serves the app; invalid options stop it with the option's name."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from axlewatch.cli import main
from tests.live_backend import free_port


def test_dashboard_command_serves_the_app(clean_env: Path) -> None:
    port, backend_port = free_port(), free_port()
    command = [
        sys.executable,
        "-m",
        "axlewatch",
        "dashboard",
        "--port",
        str(port),
        "--backend",
        f"http://127.0.0.1:{backend_port}",
        "--api-key",
        "axw_key",
    ]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 30
        while True:
            assert process.poll() is None, process.stdout.read().decode()  # type: ignore[union-attr]
            try:
                index = httpx.get(f"http://127.0.0.1:{port}/", timeout=1.0)
                break
            except httpx.TransportError:
                assert time.monotonic() < deadline, "dashboard did not start within 30 s"
                time.sleep(0.2)
        assert index.status_code == 200 and "<title>axlewatch</title>" in index.text
        layout = httpx.get(f"http://127.0.0.1:{port}/_dash-layout", timeout=5.0)
        assert layout.status_code == 200
        assert f"backend http://127.0.0.1:{backend_port}" in json.dumps(layout.json())
    finally:
        process.terminate()
        output = process.communicate(timeout=10)[0].decode()
    assert f"dashboard on http://127.0.0.1:{port} for backend" in output
    assert "Traceback" not in output and "Logging error" not in output


@pytest.mark.parametrize(
    ("option", "setting"),
    [(["--port", "0"], "dashboard_port"), (["--backend", "ftp://x"], "backend_url")],
)
def test_invalid_options_are_named(
    clean_env: Path, capsys: pytest.CaptureFixture[str], option: list[str], setting: str
) -> None:
    assert main(["dashboard", *option]) == 2
    assert f"invalid {setting}" in capsys.readouterr().err
