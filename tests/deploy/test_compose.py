"""The docker-compose demo: the file validates, and every axlewatch command in it parses.

There is no Docker engine on the CI machine, so ``docker-compose config`` (Debian's
docker-compose) is the check that can run; the commands the containers will run are
checked against the real argument parser so that the file cannot drift from the CLI.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest

from axlewatch.cli import build_parser

REPO_ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def compose_config(tmp_path_factory: pytest.TempPathFactory) -> dict:
    exe = shutil.which("docker-compose")
    if exe is None:
        reason = "docker-compose is not installed (Debian package docker-compose)"
        if os.environ.get("CI"):
            pytest.fail(reason)
        pytest.skip(reason)
    work = tmp_path_factory.mktemp("compose")
    shutil.copy(REPO_ROOT / "docker-compose.yml", work / "docker-compose.yml")
    shutil.copy(REPO_ROOT / ".env.example", work / ".env")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("AXLEWATCH_", "POSTGRES_"))}
    checked = subprocess.run(
        [exe, "--profile", "queue", "config", "-q"], cwd=work, env=env, capture_output=True
    )
    assert checked.returncode == 0, checked.stderr.decode()
    result = subprocess.run(
        [exe, "--profile", "queue", "config"], cwd=work, env=env, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    import yaml  # docker-compose's own dependency on Debian; PyYAML comes with uvicorn[standard]

    return yaml.safe_load(result.stdout)


def test_compose_has_the_demo_services(compose_config: dict) -> None:
    services = compose_config["services"]
    assert {"postgres", "backend", "dashboard", "worker", "redis", "process"} <= set(services)
    assert "pgdata" in compose_config["volumes"]
    assert services["postgres"]["healthcheck"]["test"]
    backend = services["backend"]
    assert backend["depends_on"]["postgres"]["condition"] == "service_healthy"
    assert backend["environment"]["AXLEWATCH_DATABASE_URL"].startswith("postgresql+psycopg://")


def test_no_secret_is_committed() -> None:
    tracked = subprocess.run(
        ["git", "ls-files"], cwd=REPO_ROOT, capture_output=True, text=True
    ).stdout.split()
    assert ".env" not in tracked
    assert ".env.example" in tracked or not tracked


def _axlewatch_commands(service: dict) -> list[list[str]]:
    command = service.get("command") or ["serve"]
    if command[:2] == ["sh", "-c"]:
        script = command[2].replace("$$", "$")
        parts = [p.strip() for p in script.replace("exec ", "").split("&&")]
        return [shlex.split(os.path.expandvars(p))[1:] for p in parts]
    return [list(command)]


def test_every_container_command_parses(compose_config: dict) -> None:
    parser = build_parser()
    for name, service in compose_config["services"].items():
        if service.get("image", "").startswith(("postgres", "redis")):
            continue
        for argv in _axlewatch_commands(service):
            try:
                parser.parse_args(argv)
            except SystemExit as exc:  # argparse reports and exits on a bad command
                pytest.fail(f"service {name}: `axlewatch {shlex.join(argv)}` does not parse: {exc}")


def test_dockerfile_runs_as_non_root_with_a_health_check() -> None:
    text = (REPO_ROOT / "Dockerfile").read_text()
    assert "USER axlewatch" in text
    assert "HEALTHCHECK" in text
    assert text.count("FROM ") >= 2
    assert "requirements.lock" in text
