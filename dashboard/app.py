"""The Dash application: navigation bar, URL routing to the pages, and serving.

``create_app(backend_url, api_key)`` builds the app; ``run(...)`` serves it with waitress in
the calling thread (``axlewatch dashboard``), ``start(...)`` from a background thread (the demo,
the tests) and returns a handle with ``url`` and ``stop()``. All assets (Bootstrap, the app's
CSS, Dash's scripts) are served locally: the dashboard needs no internet access.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import dash_bootstrap_components as dbc
from dash import Dash, Input, Output, State, dcc, html
from waitress.server import create_server
from waitress.wasyncore import close_all

from dashboard.client import BackendClient
from dashboard.links import ALARMS_PATH, FLEET_PATH, axlebox_id_of_path, parse_query
from dashboard.pages import alarms, axlebox, fleet

log = logging.getLogger("axlewatch.dashboard")

ASSETS = Path(__file__).resolve().parent / "assets"


def navbar(backend_url: str) -> dbc.Navbar:
    """The top bar: brand, page links and the backend in use."""
    return dbc.Navbar(
        dbc.Container(
            [
                dbc.NavbarBrand("axlewatch", href=FLEET_PATH, className="fw-bold"),
                dbc.Nav(
                    [
                        dbc.NavItem(dbc.NavLink("Fleet", href=FLEET_PATH, active="exact")),
                        dbc.NavItem(dbc.NavLink("Alarms", href=ALARMS_PATH, active="exact")),
                    ],
                    className="me-auto",
                    navbar=True,
                ),
                html.Small(f"backend {backend_url}", className="text-light opacity-75"),
            ],
            fluid=True,
        ),
        color="dark",
        dark=True,
        className="mb-3",
    )


def page_for(pathname: str | None, search: str | None, has_admin_key: bool) -> Any:
    """The layout of the page at ``pathname`` with the state held in ``search``."""
    path = pathname or FLEET_PATH
    query = parse_query(search)
    if path == FLEET_PATH:
        return fleet.layout(query)
    if path.rstrip("/") == ALARMS_PATH:
        return alarms.layout(query, has_admin_key)
    axlebox_id = axlebox_id_of_path(path)
    if axlebox_id is not None:
        return axlebox.layout(axlebox_id, query)
    return dbc.Alert(
        [
            html.H5("Page not found", className="alert-heading"),
            html.P(["There is no page at ", html.Code(path), ". "]),
            dcc.Link("Go to the fleet overview", href=FLEET_PATH),
        ],
        color="warning",
    )


def create_app(backend_url: str, api_key: str, admin_key: str = "") -> Dash:
    """The dashboard for the backend at ``backend_url``, reading with ``api_key``.

    ``admin_key`` (optional) lets users acknowledge alarms without typing an admin key; it is
    kept in this process only.
    """
    client = BackendClient(backend_url, api_key, admin_key=admin_key)
    app = Dash(
        __name__,
        title="axlewatch",
        assets_folder=str(ASSETS),
        suppress_callback_exceptions=True,
        update_title="",  # keep the tab title while callbacks run
    )
    app.layout = html.Div(
        [
            dcc.Location(id="url", refresh=False),
            navbar(client.base_url),
            dbc.Container(html.Div(id="page"), fluid=True, className="pb-4"),
        ]
    )

    @app.callback(Output("page", "children"), Input("url", "pathname"), State("url", "search"))
    def route(pathname: str | None, search: str | None) -> Any:
        return page_for(pathname, search, bool(admin_key))

    fleet.register(app, client)
    axlebox.register(app, client)
    alarms.register(app, client)
    return app


@dataclass
class RunningDashboard:
    """A dashboard served from a background thread; ``stop()`` ends it."""

    url: str
    server: Any
    thread: threading.Thread
    sockets: dict[int, Any]

    def stop(self) -> None:
        """Stop serving: finish the worker threads, close every socket, join the thread."""
        self.server.task_dispatcher.shutdown(cancel_pending=True, timeout=5)
        close_all(self.sockets, ignore_all=True)  # listener and open connections: run() returns
        self.thread.join(timeout=5)


def _server(app: Dash, host: str, port: int, threads: int, sockets: dict[int, Any]) -> Any:
    return create_server(
        app.server, map=sockets, host=host, port=port, threads=threads, ident="axlewatch-dashboard"
    )


def start(
    backend_url: str,
    api_key: str,
    host: str = "127.0.0.1",
    port: int = 0,
    admin_key: str = "",
    threads: int = 8,
) -> RunningDashboard:
    """Serve the dashboard from a background thread (the demo, tests); port 0 picks a free one."""
    sockets: dict[int, Any] = {}
    server = _server(create_app(backend_url, api_key, admin_key), host, port, threads, sockets)
    thread = threading.Thread(target=server.run, name="axlewatch-dashboard", daemon=True)
    thread.start()
    url = f"http://{host}:{server.effective_port}"
    log.info("dashboard on %s for backend %s", url, backend_url)
    return RunningDashboard(url, server, thread, sockets)


def run(
    backend_url: str,
    api_key: str,
    host: str = "127.0.0.1",
    port: int = 8050,
    admin_key: str = "",
    threads: int = 8,
) -> None:
    """Serve the dashboard with waitress in this thread until interrupted."""
    server = _server(create_app(backend_url, api_key, admin_key), host, port, threads, {})
    log.info("dashboard on http://%s:%s for backend %s", host, server.effective_port, backend_url)
    server.run()
