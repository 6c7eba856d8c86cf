"""Deep links: the URL of every page holds what the page shows (train, axlebox, window, range)."""

from __future__ import annotations

from urllib.parse import parse_qs, quote, urlencode

FLEET_PATH = "/"
ALARMS_PATH = "/alarms"
AXLEBOX_PREFIX = "/axlebox/"


def parse_query(search: str | None) -> dict[str, str]:
    """``?a=1&b=x`` as ``{"a": "1", "b": "x"}`` (first value of each key, empty ones dropped)."""
    parsed = parse_qs((search or "").lstrip("?"), keep_blank_values=False)
    return {key: values[0] for key, values in parsed.items() if values and values[0]}


def build_query(**params: str | int | None) -> str:
    """``?a=1&b=x`` from the given parameters, leaving out the empty ones ("" when none)."""
    kept = {key: str(value) for key, value in params.items() if value not in (None, "")}
    return "?" + urlencode(kept) if kept else ""


def fleet_href(train: str | None = None, state: str | None = None) -> str:
    """The fleet page, optionally filtered by train and by comma-separated states."""
    return FLEET_PATH + build_query(train=train, state=state)


def axlebox_href(
    axlebox_id: str,
    window: str | None = None,
    start: str | None = None,
    end: str | None = None,
) -> str:
    """The page of one axlebox, optionally at one window and over a time range."""
    return AXLEBOX_PREFIX + quote(axlebox_id) + build_query(window=window, start=start, end=end)


def axlebox_id_of_path(pathname: str) -> str | None:
    """The axlebox id in ``/axlebox/<id>``, or None for another path."""
    if not pathname.startswith(AXLEBOX_PREFIX):
        return None
    axlebox_id = pathname[len(AXLEBOX_PREFIX) :].strip("/")
    return axlebox_id or None
