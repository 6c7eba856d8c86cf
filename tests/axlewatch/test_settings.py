"""Settings: defaults, environment and .env overrides, invalid values rejected."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import ValidationError

from axlewatch.settings import load_settings


def test_defaults_use_embedded_sqlite_in_user_data_dir(clean_env: Path) -> None:
    settings = load_settings()
    assert settings.processing == "inline"
    assert settings.port == 8000
    expected = clean_env / "xdg" / "axlewatch" / "axlewatch.db"
    assert settings.resolved_database_url == f"sqlite:///{expected}"


def test_environment_overrides(clean_env: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AXLEWATCH_PORT", "9123")
    monkeypatch.setenv("AXLEWATCH_DATABASE_URL", "postgresql+psycopg://u@127.0.0.1/db")
    settings = load_settings()
    assert settings.port == 9123
    assert settings.resolved_database_url == "postgresql+psycopg://u@127.0.0.1/db"


def test_env_file_is_read_and_environment_wins(
    clean_env: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (clean_env / ".env").write_text("AXLEWATCH_PORT=9001\nAXLEWATCH_LOG_LEVEL=DEBUG\n")
    assert load_settings().port == 9001
    monkeypatch.setenv("AXLEWATCH_PORT", "9002")
    settings = load_settings()
    assert settings.port == 9002
    assert settings.log_level == "DEBUG"


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("AXLEWATCH_PORT", "70000", "less than or equal to 65535"),
        ("AXLEWATCH_PORT", "eighty", "valid integer"),
        ("AXLEWATCH_DATABASE_URL", "mysql://x", "must be an SQLAlchemy URL"),
        ("AXLEWATCH_PROCESSING", "batch", "inline"),
        ("AXLEWATCH_BACKEND_URL", "127.0.0.1:8000", "http://"),
        ("AXLEWATCH_MIN_SAMPLE_RATE_HZ", "500000", "below max_sample_rate_hz"),
    ],
)
def test_invalid_values_are_rejected_with_the_reason(
    clean_env: Path, monkeypatch: pytest.MonkeyPatch, name: str, value: str, message: str
) -> None:
    monkeypatch.setenv(name, value)
    with pytest.raises(ValidationError) as info:
        load_settings()
    assert message in str(info.value)
