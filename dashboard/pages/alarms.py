"""Alarms page: open and past alarms with their evidence, filters, paging and acknowledgement.

Acknowledging needs an ``admin`` key: typed by the user into a password field (it travels with
that one request and is kept nowhere), or given to the dashboard process with ``--admin-key``.
Filters and the page number live in the URL.
"""

from __future__ import annotations

from typing import Any

import dash_bootstrap_components as dbc
from dash import ALL, Dash, Input, Output, State, ctx, dcc, html, no_update

from dashboard.client import BackendClient, BackendError
from dashboard.components import data_attributes, display_time, error_alert, guarded
from dashboard.links import axlebox_href, build_query
from dashboard.theme import NO_DATA, STATE_STYLES

PAGE_SIZE = 25
REFRESH_MS = 10000
ACKNOWLEDGED = {"yes": True, "no": False}


def page_of(query: dict[str, str]) -> int:
    """The zero-based page number in the URL (``?page=`` is one-based; bad values give 0)."""
    try:
        return max(int(query.get("page", "1")) - 1, 0)
    except ValueError:
        return 0


def _select(select_id: str, value: str, options: list[tuple[str, str]]) -> dbc.Select:
    return dbc.Select(
        id=select_id,
        value=value,
        options=[{"label": label, "value": v} for v, label in options],
    )


def layout(query: dict[str, str], has_admin_key: bool) -> html.Div:
    """The page skeleton; the table fills in through the callbacks."""
    filters = dbc.Row(
        [
            dbc.Col(
                [
                    dbc.Label("State"),
                    _select(
                        "alarms-state",
                        query.get("state", "open"),
                        [("open", "Open"), ("cleared", "Cleared"), ("all", "All")],
                    ),
                ],
                md=2,
            ),
            dbc.Col(
                [
                    dbc.Label("Train"),
                    dcc.Dropdown(
                        id="alarms-train",
                        value=query.get("train"),
                        options=[query["train"]] if "train" in query else [],
                        placeholder="All trains",
                    ),
                ],
                md=3,
            ),
            dbc.Col(
                [
                    dbc.Label("Fault"),
                    _select(
                        "alarms-fault",
                        query.get("fault", "any"),
                        [("any", "Any"), ("outer", "Outer race"), ("inner", "Inner race")],
                    ),
                ],
                md=2,
            ),
            dbc.Col(
                [
                    dbc.Label("Acknowledged"),
                    _select(
                        "alarms-ack",
                        query.get("ack", "any"),
                        [("any", "Any"), ("no", "Not yet"), ("yes", "Yes")],
                    ),
                ],
                md=2,
            ),
        ],
        className="g-3 mb-3",
    )
    key_help = (
        "Leave empty to use the admin key the dashboard was started with."
        if has_admin_key
        else "Needed to acknowledge; sent with that request only, kept nowhere."
    )
    ack_settings = dbc.Card(
        dbc.CardBody(
            dbc.Row(
                [
                    dbc.Col(
                        [
                            dbc.Label("Your name", html_for="alarms-by"),
                            dbc.Input(id="alarms-by", placeholder="e.g. j.doe", type="text"),
                        ],
                        md=4,
                    ),
                    dbc.Col(
                        [
                            dbc.Label("Admin key", html_for="alarms-admin-key"),
                            dbc.Input(id="alarms-admin-key", type="password", autocomplete="off"),
                            dbc.FormText(key_help),
                        ],
                        md=5,
                    ),
                ],
                className="g-3",
            )
        ),
        className="mb-3",
    )
    modal = dbc.Modal(
        [
            dbc.ModalHeader(dbc.ModalTitle(id="alarms-ack-title")),
            dbc.ModalBody(
                [
                    dbc.Label("Comment", html_for="alarms-ack-comment"),
                    dbc.Textarea(id="alarms-ack-comment", placeholder="e.g. inspect at depot"),
                    html.Div(id="alarms-ack-error", className="mt-2"),
                ]
            ),
            dbc.ModalFooter(
                [
                    dbc.Button("Cancel", id="alarms-ack-cancel", color="secondary"),
                    dbc.Button("Acknowledge", id="alarms-ack-confirm", color="primary"),
                ]
            ),
        ],
        id="alarms-ack-modal",
        is_open=False,
    )
    paging = html.Div(
        [
            dbc.Button("‹ Newer", id="alarms-prev", size="sm", color="secondary", outline=True),
            dbc.Button(
                "Older ›",
                id="alarms-next",
                size="sm",
                color="secondary",
                outline=True,
                className="ms-2",
            ),
        ],
        className="mt-2",
    )
    return html.Div(
        [
            html.H2("Alarms", className="page-title"),
            filters,
            ack_settings,
            html.Div(id="alarms-feedback"),
            dcc.Store(id="alarms-page", data=page_of(query)),
            dcc.Store(id="alarms-refresh", data=0),
            dcc.Store(id="alarms-ack-target"),
            dcc.Interval(id="alarms-interval", interval=REFRESH_MS),
            dcc.Loading(html.Div(id="alarms-table"), delay_show=400),
            paging,
            modal,
        ]
    )


def evidence_text(evidence: dict[str, Any]) -> str:
    """``confidence 0.97; BPFO 12.3 > 4.0`` from an alarm's evidence (exceeded ones only)."""
    parts = [f"confidence {evidence.get('confidence', 0):.2f}"]
    for name, indicator in (evidence.get("indicators") or {}).items():
        if indicator.get("exceeded"):
            parts.append(f"{name.upper()} {indicator['score']:.3g} > {indicator['threshold']:.3g}")
    return "; ".join(parts)


def _state_pill(state: str) -> html.Span:
    style = STATE_STYLES["alarm" if state == "open" else NO_DATA]
    return html.Span(
        state,
        className="state-badge",
        style={"backgroundColor": style.colour, "color": style.text_colour},
    )


def alarm_row(alarm: dict[str, Any]) -> html.Tr:
    """One alarm: what, where (linked to the alarming window), when, evidence, acknowledgement."""
    if alarm["acknowledged"]:
        ack: Any = html.Span(
            f"by {alarm['acknowledged_by']} at {display_time(alarm['acknowledged_at'])}"
            + (f": {alarm['ack_comment']}" if alarm.get("ack_comment") else ""),
            className="small",
        )
    else:
        ack = dbc.Button(
            "Acknowledge",
            id={"type": "alarm-ack", "alarm": alarm["id"]},
            size="sm",
            color="primary",
            outline=True,
        )
    cleared = alarm.get("cleared_at")
    return html.Tr(
        [
            html.Td(str(alarm["id"])),
            html.Td(_state_pill(alarm["state"])),
            html.Td(alarm["fault"]),
            html.Td(
                dcc.Link(
                    alarm["axlebox_id"],
                    href=axlebox_href(alarm["axlebox_id"], window=alarm["last_window_id"]),
                    className="alarm-link",
                )
            ),
            html.Td(display_time(alarm["raised_at"])),
            html.Td(f"{display_time(cleared)} ({alarm.get('clear_reason')})" if cleared else "–"),
            html.Td(str(alarm["n_windows"])),
            html.Td(evidence_text(alarm.get("evidence") or {}), className="small"),
            html.Td(ack),
        ],
        **data_attributes(
            {"alarm": str(alarm["id"]), "acknowledged": str(alarm["acknowledged"]).lower()}
        ),
    )


def alarms_table(page: dict[str, Any], offset: int) -> html.Div:
    """The table of one page of alarms with its position in the whole list."""
    items, total = page["items"], page["total"]
    if not items:
        return html.Div(dbc.Alert("No alarm matches these filters.", color="info"))
    header = html.Thead(
        html.Tr(
            [
                html.Th(h)
                for h in (
                    "id",
                    "state",
                    "fault",
                    "axlebox (at alarming window)",
                    "raised",
                    "cleared",
                    "windows",
                    "evidence",
                    "acknowledgement",
                )
            ]
        )
    )
    return html.Div(
        [
            dbc.Table(
                [header, html.Tbody([alarm_row(a) for a in items])],
                size="sm",
                hover=True,
                responsive=True,
                id="alarms-list",
            ),
            html.Small(f"Alarms {offset + 1}–{offset + len(items)} of {total}, newest first."),
        ]
    )


def register(app: Dash, client: BackendClient) -> None:
    """The alarms page's callbacks."""
    filters = (
        Input("alarms-state", "value"),
        Input("alarms-train", "value"),
        Input("alarms-fault", "value"),
        Input("alarms-ack", "value"),
    )

    @app.callback(
        Output("alarms-table", "children"),
        *filters,
        Input("alarms-page", "data"),
        Input("alarms-refresh", "data"),
        Input("alarms-interval", "n_intervals"),
    )
    @guarded
    def render(state: str, train: str | None, fault: str, ack: str, page: int, *_: Any) -> Any:
        offset = page * PAGE_SIZE
        result = client.alarms(
            state=None if state == "all" else state,
            train_id=train or None,
            fault=None if fault == "any" else fault,
            acknowledged=ACKNOWLEDGED.get(ack),
            limit=PAGE_SIZE,
            offset=offset,
        )
        return alarms_table(result, offset)

    @app.callback(Output("alarms-train", "options"), Input("alarms-train", "id"))
    def train_options(_: str) -> list[dict[str, str]]:
        try:
            return [{"label": t["id"], "value": t["id"]} for t in client.trains()]
        except BackendError:
            return []  # the table says what is wrong

    @app.callback(
        Output("alarms-page", "data", allow_duplicate=True),
        Input("alarms-prev", "n_clicks"),
        Input("alarms-next", "n_clicks"),
        State("alarms-page", "data"),
        prevent_initial_call=True,
    )
    def turn_page(_: int | None, __: int | None, page: int) -> int:
        return max(page + (1 if ctx.triggered_id == "alarms-next" else -1), 0)

    @app.callback(
        Output("alarms-page", "data", allow_duplicate=True),
        *filters,
        prevent_initial_call=True,
    )
    def first_page(*_: Any) -> int:
        return 0

    @app.callback(
        Output("url", "search", allow_duplicate=True),
        *filters,
        Input("alarms-page", "data"),
        prevent_initial_call=True,
    )
    def keep_in_url(state: str, train: str | None, fault: str, ack: str, page: int) -> str:
        return build_query(
            state=None if state == "open" else state,
            train=train,
            fault=None if fault == "any" else fault,
            ack=None if ack == "any" else ack,
            page=page + 1 if page else None,
        )

    @app.callback(
        Output("alarms-ack-modal", "is_open"),
        Output("alarms-ack-target", "data"),
        Output("alarms-ack-title", "children"),
        Output("alarms-ack-error", "children"),
        Input({"type": "alarm-ack", "alarm": ALL}, "n_clicks"),
        prevent_initial_call=True,
    )
    def open_ack(clicks: list[int | None]) -> Any:
        if not isinstance(ctx.triggered_id, dict) or not any(clicks):
            return no_update, no_update, no_update, no_update
        alarm_id = int(ctx.triggered_id["alarm"])
        return True, alarm_id, f"Acknowledge alarm {alarm_id}", None

    @app.callback(
        Output("alarms-ack-modal", "is_open", allow_duplicate=True),
        Input("alarms-ack-cancel", "n_clicks"),
        prevent_initial_call=True,
    )
    def cancel_ack(_: int | None) -> bool:
        return False

    @app.callback(
        Output("alarms-ack-modal", "is_open", allow_duplicate=True),
        Output("alarms-ack-error", "children", allow_duplicate=True),
        Output("alarms-feedback", "children"),
        Output("alarms-refresh", "data"),
        Input("alarms-ack-confirm", "n_clicks"),
        State("alarms-ack-target", "data"),
        State("alarms-by", "value"),
        State("alarms-ack-comment", "value"),
        State("alarms-admin-key", "value"),
        State("alarms-refresh", "data"),
        prevent_initial_call=True,
    )
    def confirm_ack(
        _: int | None,
        alarm_id: int | None,
        by: str | None,
        comment: str | None,
        admin_key: str | None,
        refresh: int,
    ) -> Any:
        if alarm_id is None:
            return no_update, no_update, no_update, no_update
        name = (by or "").strip()
        if not name:
            message = dbc.Alert("Enter your name above to acknowledge.", color="warning")
            return True, message, no_update, no_update
        try:
            alarm = client.acknowledge(alarm_id, name, (comment or "").strip(), admin_key or "")
        except BackendError as exc:
            return True, error_alert(exc), no_update, no_update
        done = dbc.Alert(
            f"Alarm {alarm['id']} on {alarm['axlebox_id']} acknowledged by "
            f"{alarm['acknowledged_by']}.",
            color="success",
            dismissable=True,
            id="alarms-ack-done",
        )
        return False, None, done, refresh + 1
