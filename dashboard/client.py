"""The dashboard's only way to the data: the backend's HTTP API (docs/api.md) over httpx.

Every failure becomes a ``BackendError`` whose ``message`` is written for the person at the
browser: an unreachable backend, a rejected key, a missing role or a missing object each say
so plainly, so that no page ever shows a traceback.
"""

from __future__ import annotations

from typing import Any

import httpx
import numpy as np

API = "/api/v1"


class BackendError(Exception):
    """A backend request failed. ``kind`` is one of ``unreachable``, ``unauthorized``,
    ``forbidden``, ``not_found``, ``conflict``, ``gone``, ``invalid`` or ``server``."""

    def __init__(self, kind: str, message: str, status: int | None = None) -> None:
        super().__init__(message)
        self.kind = kind
        self.message = message
        self.status = status


_KIND_OF_STATUS = {
    401: "unauthorized",
    403: "forbidden",
    404: "not_found",
    409: "conflict",
    410: "gone",
    422: "invalid",
}


def _error_of_response(response: httpx.Response, base_url: str) -> BackendError:
    """The ``BackendError`` for a non-2xx answer, using the API's error body when it has one."""
    status = response.status_code
    try:
        detail = str(response.json()["error"]["message"])
    except (ValueError, KeyError, TypeError):
        detail = response.text.strip()[:200] or response.reason_phrase
    kind = _KIND_OF_STATUS.get(status, "server")
    if kind == "unauthorized":
        message = (
            f"The backend at {base_url} rejected the API key (401: {detail}). "
            "Start the dashboard with a valid key: axlewatch dashboard --api-key KEY "
            "(create one with: axlewatch keys create --role read)."
        )
    elif kind == "forbidden":
        message = f"The API key lacks the role for this (403: {detail})."
    else:
        message = f"The backend answered {status}: {detail}"
    return BackendError(kind, message, status)


class BackendClient:
    """Typed reads and the acknowledgement of the backend API, with one ``read`` key.

    ``admin_key`` (optional) is the key used to acknowledge alarms when the user does not type
    one; it is kept in this process only.
    """

    def __init__(
        self,
        base_url: str,
        api_key: str,
        admin_key: str = "",
        timeout_s: float = 10.0,
    ) -> None:
        self.base_url = base_url.rstrip("/")
        self.admin_key = admin_key
        self._http = httpx.Client(
            base_url=self.base_url,
            headers={"X-API-Key": api_key},
            timeout=timeout_s,
            limits=httpx.Limits(max_connections=16, max_keepalive_connections=16),
        )

    def close(self) -> None:
        """Close the connection pool."""
        self._http.close()

    def _request(self, method: str, path: str, **kwargs: Any) -> httpx.Response:
        try:
            response = self._http.request(method, path, **kwargs)
        except httpx.TransportError as exc:
            raise BackendError(
                "unreachable",
                f"The backend at {self.base_url} is unreachable ({type(exc).__name__}: {exc}). "
                "Check that 'axlewatch serve' is running and that --backend points at it.",
            ) from exc
        if response.status_code >= 400:
            raise _error_of_response(response, self.base_url)
        return response

    def _get(self, path: str, **params: Any) -> Any:
        query = {k: v for k, v in params.items() if v is not None and v != ""}
        return self._request("GET", API + path, params=query).json()

    # Assets and health -------------------------------------------------------------------

    def fleet_summary(self, train_id: str | None = None) -> dict[str, Any]:
        """``GET /fleet/summary``: counts and one item per axlebox."""
        return self._get("/fleet/summary", train_id=train_id)

    def trains(self) -> list[dict[str, Any]]:
        """``GET /trains``: every registered train."""
        return self._get("/trains")["items"]

    def axlebox(self, axlebox_id: str) -> dict[str, Any]:
        """``GET /axleboxes/{id}``: the slot, its bearing, baseline and health."""
        return self._get(f"/axleboxes/{axlebox_id}")

    # History -----------------------------------------------------------------------------

    def trend(
        self,
        axlebox_id: str,
        max_points: int,
        start: str | None = None,
        end: str | None = None,
    ) -> dict[str, Any]:
        """``GET /axleboxes/{id}/trend`` down-sampled by the backend to ``max_points``."""
        return self._get(
            f"/axleboxes/{axlebox_id}/trend", start=start, end=end, max_points=max_points
        )

    def latest_window_id(
        self, axlebox_id: str, start: str | None = None, end: str | None = None
    ) -> str | None:
        """The id of the last window recorded in the range (None when it holds none)."""
        points = self.trend(axlebox_id, 2, start, end)["points"]
        return str(points[-1]["window_id"]) if points else None

    def waterfall(
        self,
        axlebox_id: str,
        max_times: int,
        max_frequencies: int,
        max_frequency_hz: float | None = None,
        start: str | None = None,
        end: str | None = None,
    ) -> dict[str, Any]:
        """``GET /axleboxes/{id}/waterfall``: envelope spectra over time as a matrix, from 0 to
        ``max_frequency_hz`` (default: the spectra's smallest Nyquist frequency)."""
        return self._get(
            f"/axleboxes/{axlebox_id}/waterfall",
            start=start,
            end=end,
            max_times=max_times,
            max_frequencies=max_frequencies,
            max_frequency_hz=max_frequency_hz,
        )

    def window(self, window_id: str) -> dict[str, Any]:
        """``GET /windows/{id}``: diagnosis, spectra and markers of one window."""
        return self._get(f"/windows/{window_id}")

    def window_samples(self, window_id: str) -> tuple[float, np.ndarray] | None:
        """Sample rate (Hz) and raw samples (m/s²) of a window; None once retention removed them."""
        try:
            response = self._request(
                "GET", f"{API}/windows/{window_id}/samples", params={"format": "binary"}
            )
        except BackendError as exc:
            if exc.kind == "gone":
                return None
            raise
        rate_hz = float(response.headers["X-Axlewatch-Sample-Rate-Hz"])
        return rate_hz, np.frombuffer(response.content, dtype="<f4")

    # Alarms ------------------------------------------------------------------------------

    def alarms(
        self,
        state: str | None = None,
        train_id: str | None = None,
        fault: str | None = None,
        acknowledged: bool | None = None,
        limit: int = 25,
        offset: int = 0,
    ) -> dict[str, Any]:
        """``GET /alarms`` with filters, newest first: ``{"items": [...], "total": n}``."""
        return self._get(
            "/alarms",
            state=state,
            train_id=train_id,
            fault=fault,
            acknowledged=None if acknowledged is None else str(acknowledged).lower(),
            limit=limit,
            offset=offset,
        )

    def acknowledge(
        self, alarm_id: int, by: str, comment: str, admin_key: str = ""
    ) -> dict[str, Any]:
        """``POST /alarms/{id}/ack`` with an ``admin`` key (the given one, else the process's)."""
        key = admin_key or self.admin_key
        if not key:
            raise BackendError(
                "unauthorized",
                "Acknowledging needs an admin key: enter it above, or start the dashboard "
                "with --admin-key.",
            )
        try:
            response = self._request(
                "POST",
                f"{API}/alarms/{alarm_id}/ack",
                json={"by": by, "comment": comment},
                headers={"X-API-Key": key},
            )
        except BackendError as exc:
            if exc.kind in ("unauthorized", "forbidden"):
                raise BackendError(
                    exc.kind,
                    f"The backend refused the admin key ({exc.status}): acknowledging needs "
                    "a valid key with the admin role.",
                    exc.status,
                ) from exc
            raise
        return response.json()
