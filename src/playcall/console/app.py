"""The console's ASGI application (Starlette): the HTTP API, the WebSocket feed and the
static front end. docs/console.md describes the API; /api/openapi.json serves it.

Errors are JSON ``{"error": MESSAGE}`` with the status: 400 invalid input, 401 not
signed in (or a wrong key), 403 not allowed (an observer, a cross-site request), 404
unknown vehicle, team or playbook, 409 not possible now (e.g. injecting into a vehicle
that is not simulated), 413 body too large, 415 not JSON, 429 too many attempts (with
``Retry-After``).

Every play call and sensor injection is signed with the key of the signed-in operator
and written to the mission log with who made it (name, role, fleet operator, remote
address: the TCP peer, or with trusted proxies the client they name): records
``call-sent`` and ``sensors-sent`` of the console's source ``operator:<console id>``,
with a ``console`` object.

Why one module of this size: the console's routes share its authentication, sessions and
rate limits, and the OpenAPI document describes them from this one place.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import time
from collections.abc import AsyncIterator, Awaitable, Callable, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import HTTPConnection, Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.types import ASGIApp, Message, Receive, Scope, Send
from starlette.websockets import WebSocket, WebSocketDisconnect, WebSocketState

from playcall.console.auth import COOKIE, SESSION_TTL_S, AuthError, Session, Sessions
from playcall.console.backend import ConsoleBackend
from playcall.console.design import DesignLibrary, DraftError, analyse_text, diagnostic_json
from playcall.console.live import LiveState, VehicleKit, fleet_kits
from playcall.console.openapi import openapi_document
from playcall.fleet.messages import new_id
from playcall.playbook.model import Playbook

STATIC = Path(__file__).resolve().parent / "static"
MAX_BODY = 16 * 1024
MAX_DRAFT_BODY = 300 * 1024
MAX_WS_MESSAGE = 4096
WS_HEARTBEAT_S = 5.0
WS_MIN_INTERVAL_S = 0.1
RESEND_S = 0.3

CSP = (
    "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data:; connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; "
    "form-action 'self'"
)



MAX_JSON_DEPTH = 32
"""Deepest nesting of arrays and objects accepted in a request body or a WebSocket
message: the API's documents are two levels deep."""


class _BadJson(ValueError):
    """JSON that parses but is refused: nested too deep, or a key given twice."""


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _BadJson(f"the key {key!r} is given twice")
        out[key] = value
    return out


def _depth(text: str) -> int:
    """The deepest nesting of [ and { outside strings (one pass, no recursion)."""
    deepest = depth = 0
    in_string = escaped = False
    for char in text:
        if in_string:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                in_string = False
        elif char == '"':
            in_string = True
        elif char in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif char in "]}":
            depth -= 1
    return deepest


def _loads(text: str) -> Any:
    """``json.loads`` that refuses deep nesting (before parsing: the parser would recurse)
    and duplicate keys, with :class:`_BadJson`."""
    if _depth(text) > MAX_JSON_DEPTH:
        raise _BadJson(f"nested deeper than {MAX_JSON_DEPTH} levels")
    return json.loads(text, object_pairs_hook=_no_duplicates)


class ApiError(Exception):
    """An API error: ``status``, ``message``, extra JSON fields and response headers."""

    def __init__(
        self, status: int, message: str, *, headers: dict[str, str] | None = None, **extra: Any
    ) -> None:
        super().__init__(message)
        self.status = status
        self.message = message
        self.headers = headers or {}
        self.extra = extra


def _error(
    status: int, message: str, *, headers: dict[str, str] | None = None, **extra: Any
) -> JSONResponse:
    return JSONResponse({"error": message, **extra}, status_code=status, headers=headers)


class SecurityHeaders:
    """Headers on every HTTP response: no framing, no sniffing, a strict CSP, and no
    caching of the API."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        api = str(scope.get("path", "")).startswith("/api/")

        async def wrapped(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                headers += [
                    (b"x-content-type-options", b"nosniff"),
                    (b"x-frame-options", b"DENY"),
                    (b"referrer-policy", b"no-referrer"),
                    (b"content-security-policy", CSP.encode()),
                ]
                if api:
                    headers.append((b"cache-control", b"no-store"))
                message = {**message, "headers": headers}
            await send(message)

        await self.app(scope, receive, wrapped)


_KIND_NAMES: dict[type, str] = {str: "a string", bool: "true or false", type(None): "null"}


def _is(value: Any, kind: type) -> bool:
    """Whether a JSON value is of ``kind`` (``type(None)`` for null; true/false are not
    numbers)."""
    if kind is type(None):
        return value is None
    if kind is bool:
        return isinstance(value, bool)
    return isinstance(value, kind) and not isinstance(value, bool)


def _remote(conn: HTTPConnection) -> str:
    return conn.client.host if conn.client is not None else "unknown"


def _same_origin(conn: HTTPConnection) -> bool:
    """A request without Origin (not from a browser page), or from this very origin."""
    origin = conn.headers.get("origin")
    if origin is None:
        return True
    host = conn.headers.get("host", "")
    try:
        parts = urlsplit(origin)
    except ValueError:
        return False
    return parts.scheme in ("http", "https") and parts.netloc == host


class Console:
    """The console over one :class:`~playcall.console.backend.ConsoleBackend`."""

    def __init__(
        self,
        backend: ConsoleBackend,
        *,
        design: Sequence[Playbook] = (),
        allowed_hosts: Sequence[str] | None = None,
        secure_cookie: bool = False,
        ack_timeout: float = 2.0,
        play_script: bool = False,
    ) -> None:
        self.backend = backend
        self.fleet = backend.fleet
        self.kits: dict[str, VehicleKit] = fleet_kits(self.fleet)
        self.live = LiveState(self.fleet, self.kits, mission_time=backend.mission_time)
        self.live.attach(backend.monitor)
        if backend.team is not None:
            self.live.attach_team(backend.team)
        self.sessions = Sessions(backend.operator_keys if self.fleet.operators else backend.key)
        self.secure_cookie = secure_cookie
        self.ack_timeout = ack_timeout
        self.play_script = play_script
        self.log_source = f"operator:{backend.sender}"
        self.log_boot = new_id("boot-")
        self.design = DesignLibrary()
        by_playbook: dict[int, list[str]] = {}
        books: dict[int, Playbook] = {}
        for spec in self.fleet.vehicles:
            playbook = self.fleet.playbook_of(spec.id)
            if playbook is not None:
                by_playbook.setdefault(id(playbook), []).append(spec.id)
                books[id(playbook)] = playbook
        self.layers: list[tuple[str, Playbook, tuple[str, ...]]] = []
        for ident, vehicles in by_playbook.items():
            key = self.design.add(books[ident], tuple(vehicles))
            self.layers.append((key, books[ident], tuple(vehicles)))
        for playbook in design:
            self.design.add(playbook)
        self._fleet_json = self._describe()
        self._openapi = openapi_document(self.fleet.name)
        routes = [
            Route("/", self.index, methods=["GET"]),
            Route("/api/health", self.health, methods=["GET"]),
            Route("/api/openapi.json", self.openapi, methods=["GET"]),
            Route("/api/session", self.session, methods=["GET"]),
            Route("/api/login", self.login, methods=["POST"]),
            Route("/api/logout", self.logout, methods=["POST"]),
            Route("/api/fleet", self.fleet_info, methods=["GET"]),
            Route("/api/state", self.state, methods=["GET"]),
            Route("/api/vehicles", self.vehicles, methods=["GET"]),
            Route("/api/vehicles/{vehicle}", self.vehicle, methods=["GET"]),
            Route("/api/vehicles/{vehicle}/timeline", self.timeline, methods=["GET"]),
            Route("/api/vehicles/{vehicle}/call", self.call_vehicle, methods=["POST"]),
            Route("/api/vehicles/{vehicle}/sensors", self.inject, methods=["POST"]),
            Route("/api/teams/{team}/call", self.call_team, methods=["POST"]),
            Route("/api/alerts", self.alerts, methods=["GET"]),
            Route("/api/team", self.team, methods=["GET"]),
            Route("/api/activity", self.activity, methods=["GET"]),
            Route("/api/playbooks", self.playbooks, methods=["GET"]),
            Route("/api/playbooks/check", self.check_draft, methods=["POST"]),
            Route("/api/playbooks/{ident}", self.playbook, methods=["GET"]),
            WebSocketRoute("/api/ws", self.websocket),
            Mount("/static", app=StaticFiles(directory=STATIC), name="static"),
        ]
        middleware = [Middleware(SecurityHeaders)]
        if allowed_hosts is not None:
            middleware.insert(0, Middleware(TrustedHostMiddleware, allowed_hosts=allowed_hosts))
        self.app = Starlette(
            routes=routes,
            middleware=middleware,
            exception_handlers={
                ApiError: self._api_error,  # type: ignore[dict-item]
                HTTPException: self._http_error,  # type: ignore[dict-item]
            },
            lifespan=self._lifespan,
        )

    # --- plumbing -----------------------------------------------------------------

    @contextlib.asynccontextmanager
    async def _lifespan(self, app: Starlette) -> AsyncIterator[None]:
        del app
        tasks = [asyncio.create_task(self._keep_plays())]
        if self.play_script:
            tasks.append(asyncio.create_task(self._run_script()))
        try:
            yield
        finally:
            for task in tasks:
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await task

    async def _api_error(self, request: Request, error: ApiError) -> Response:
        del request
        return _error(error.status, error.message, headers=error.headers, **error.extra)

    async def _http_error(self, request: Request, error: HTTPException) -> Response:
        if request.url.path.startswith("/api/"):
            messages = {404: f"no such resource: {request.url.path}", 405: "method not allowed"}
            message = messages.get(error.status_code, str(error.detail))
            return _error(error.status_code, message)
        return Response(str(error.detail), status_code=error.status_code, media_type="text/plain")

    def _token(self, conn: HTTPConnection) -> str | None:
        auth = conn.headers.get("authorization", "")
        if auth.lower().startswith("bearer "):
            return auth[7:].strip() or None
        return conn.cookies.get(COOKIE)

    def session_of(self, conn: HTTPConnection) -> Session | None:
        return self.sessions.get(self._token(conn))

    def _operator(self, request: Request) -> Session:
        if not _same_origin(request):
            raise ApiError(403, "cross-origin request refused")
        session = self.session_of(request)
        if session is None:
            raise ApiError(
                401,
                "not signed in: sign in as an operator with your operator name and key "
                "(POST /api/login) to call plays",
            )
        if not session.may_act:
            raise ApiError(
                403, f"{session.name} is an observer: observers cannot call plays or inject faults"
            )
        return session

    async def _json(
        self,
        request: Request,
        fields: dict[str, tuple[type, ...]],
        required: Sequence[str] = (),
        limit: int = MAX_BODY,
    ) -> dict[str, Any]:
        ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if ctype != "application/json":
            raise ApiError(415, "send the body as JSON (Content-Type: application/json)")
        chunks: list[bytes] = []
        size = 0
        async for chunk in request.stream():
            size += len(chunk)
            if size > limit:
                raise ApiError(413, f"the body is larger than {limit} bytes")
            chunks.append(chunk)
        raw = b"".join(chunks)
        try:
            data = _loads(raw.decode("utf-8"))
        except UnicodeDecodeError:
            raise ApiError(400, "the body is not UTF-8") from None
        except json.JSONDecodeError as error:
            raise ApiError(
                400,
                f"the body is not valid JSON: {error.msg} (line {error.lineno}, "
                f"column {error.colno})",
            ) from None
        except _BadJson as error:
            raise ApiError(400, f"the body is not acceptable JSON: {error}") from None
        if not isinstance(data, dict):
            raise ApiError(400, "the body must be a JSON object")
        unknown = sorted(set(data) - set(fields))
        if unknown:
            expected = ", ".join(fields) or "nothing"
            raise ApiError(400, f"unknown field {', '.join(unknown)}; expected {expected}")
        missing = [name for name in required if name not in data]
        if missing:
            raise ApiError(400, f"missing field {', '.join(missing)}")
        for name, value in data.items():
            kinds = fields[name]
            if not any(_is(value, kind) for kind in kinds):
                names = " or ".join(_KIND_NAMES.get(k, k.__name__) for k in kinds)
                raise ApiError(400, f"field {name} must be {names}")
        return data

    def _kit(self, vehicle: str) -> VehicleKit:
        kit = self.kits.get(vehicle)
        if kit is None:
            known = ", ".join(self.kits)
            raise ApiError(
                404, f"no vehicle {vehicle!r} in fleet {self.fleet.name}; its vehicles are {known}"
            )
        return kit

    def _team(self, team: str) -> tuple[str, ...]:
        for name, members in self.fleet.teams:
            if name == team:
                return members
        known = ", ".join(self.fleet.team_names) or "none"
        raise ApiError(404, f"no team {team!r} in fleet {self.fleet.name}; its teams are {known}")

    def _after(self, request: Request) -> int:
        text = request.query_params.get("after", "0")
        try:
            value = int(text)
        except ValueError:
            raise ApiError(400, f"after must be an integer, not {text!r}") from None
        if value < 0:
            raise ApiError(400, "after must be >= 0")
        return value

    def _attribution(self, session: Session, remote: str) -> dict[str, str | None]:
        return {
            "user": session.name,
            "role": session.role,
            "operator": session.operator,
            "remote": remote,
        }

    def _write(self, kind: str, data: dict[str, Any], vehicle: str | None) -> None:
        log = self.backend.log
        if log is not None:
            log.write(self.log_source, self.log_boot, kind, data, vehicle=vehicle)

    # --- fleet description ------------------------------------------------------------

    def team_plays(self, members: Sequence[str]) -> list[str]:
        """The plays every member of a team has."""
        if not members:
            return []
        first = self.kits[members[0]].plays
        return [p for p in first if all(p in self.kits[m].plays for m in members[1:])]

    def _describe(self) -> dict[str, Any]:
        from shapely.geometry import Point, Polygon
        from shapely.ops import unary_union

        layers = []
        shapes = []
        for ident, playbook, vehicles in self.layers:
            regions = []
            others = [
                Polygon(r.polygon) for r in playbook.regions if r.polygon and r.name != playbook.hub
            ]
            union = unary_union(others) if others else None
            for region in playbook.regions:
                if not region.polygon:
                    continue
                poly = Polygon(region.polygon)
                shapes.append(poly)
                hub = region.name == playbook.hub
                area = poly.difference(union) if hub and union is not None else poly
                # the name in the region's top-left corner when that is in its area
                # (vehicles fly to the middle), else in the middle
                label, anchor = area.representative_point(), "middle"
                minx, miny, maxx, maxy = poly.bounds
                inset = min(0.2, 0.05 * (maxx - minx), 0.05 * (maxy - miny))
                corner = Point(minx + inset, maxy - inset)
                if area.covers(corner):
                    label, anchor = corner, "start"
                regions.append(
                    {
                        "name": region.name,
                        "description": region.description,
                        "polygon": [list(p) for p in region.polygon],
                        "label": [round(label.x, 3), round(label.y, 3)],
                        "anchor": anchor,
                        "hub": hub,
                    }
                )
            layers.append(
                {
                    "id": ident,
                    "playbook": playbook.name,
                    "hub": playbook.hub,
                    "vehicles": list(vehicles),
                    "regions": regions,
                }
            )
        world = self.fleet.world
        points = [s.start for s in self.fleet.vehicles if s.start] + [
            t.position for t in world.targets
        ]
        if shapes:
            minx, miny, maxx, maxy = unary_union(shapes).bounds
        elif points:
            xs, ys = [p[0] for p in points], [p[1] for p in points]
            minx, miny, maxx, maxy = min(xs) - 1, min(ys) - 1, max(xs) + 1, max(ys) + 1
        else:
            minx, miny, maxx, maxy = 0.0, 0.0, 1.0, 1.0
        return {
            "fleet": self.fleet.name,
            "description": self.fleet.description,
            "mode": self.backend.mode,
            "backend": self.backend.describe(),
            "time_scale": self.backend.time_scale,
            "vehicles": [self.kits[v].to_json() for v in self.fleet.vehicle_ids],
            "teams": [
                {"team": name, "members": list(members), "plays": self.team_plays(members)}
                for name, members in self.fleet.teams
            ],
            "constraints": [
                {
                    "name": c.name,
                    "kind": c.kind,
                    "summary": c.summary(),
                    "vehicles": list(c.vehicles),
                    "description": c.description,
                }
                for c in self.fleet.constraints
            ],
            "map": {
                "layers": layers,
                "bounds": [minx, miny, maxx, maxy],
                "targets": [
                    {"name": t.name, "at": list(t.position), "sensors": list(t.sensors)}
                    for t in world.targets
                ],
            },
            "world": {
                "dt": world.dt,
                "fuel_capacity": world.fuel_capacity,
                "fuel_reserve": world.fuel_reserve,
            },
        }

    # --- pages and reads --------------------------------------------------------------

    async def index(self, request: Request) -> Response:
        del request
        return FileResponse(STATIC / "index.html", media_type="text/html")

    async def health(self, request: Request) -> Response:
        del request
        return JSONResponse({"ok": True, "fleet": self.fleet.name, "mode": self.backend.mode})

    async def openapi(self, request: Request) -> Response:
        del request
        return JSONResponse(self._openapi)

    async def session(self, request: Request) -> Response:
        session = self.session_of(request)
        if session is None:
            return JSONResponse({"signed_in": False, "role": "observer", "name": None})
        return JSONResponse({"signed_in": True, **session.to_json()})

    async def fleet_info(self, request: Request) -> Response:
        del request
        return JSONResponse(self._fleet_json)

    async def state(self, request: Request) -> Response:
        del request
        return JSONResponse(self.live.snapshot())

    async def vehicles(self, request: Request) -> Response:
        del request
        return JSONResponse([self.live.vehicle(v) for v in self.fleet.vehicle_ids])

    async def vehicle(self, request: Request) -> Response:
        kit = self._kit(request.path_params["vehicle"])
        return JSONResponse({**self.live.vehicle(kit.vehicle), "kit": kit.to_json()})

    async def timeline(self, request: Request) -> Response:
        kit = self._kit(request.path_params["vehicle"])
        after = self._after(request)
        return JSONResponse(
            {
                "vehicle": kit.vehicle,
                "lanes": {
                    "plays": list(kit.plays),
                    "mission_sensors": list(kit.mission_sensors),
                    "health_sensors": list(kit.health_sensors),
                    "behaviors": list(kit.behaviors),
                    "regions": list(kit.regions),
                },
                "samples": self.live.timeline(kit.vehicle, after),
                "trail": self.live.trail(kit.vehicle, after=0),
            }
        )

    async def alerts(self, request: Request) -> Response:
        return JSONResponse(self.live.alerts(self._after(request)))

    async def team(self, request: Request) -> Response:
        del request
        status = self.live.team()
        if status is None:
            raise ApiError(
                404,
                f"fleet {self.fleet.name} has no team constraints (docs/team.md): there is "
                "no team coordinator",
            )
        return JSONResponse(status)

    async def activity(self, request: Request) -> Response:
        return JSONResponse(self.live.activity(self._after(request)))

    # --- sign-in ----------------------------------------------------------------------

    async def login(self, request: Request) -> Response:
        if not _same_origin(request):
            raise ApiError(403, "cross-origin request refused")
        body = await self._json(
            request,
            {"role": (str,), "key": (str, type(None)), "name": (str, type(None))},
            required=("role",),
        )
        try:
            token, session = self.sessions.login(
                body["role"], body.get("key"), body.get("name"), _remote(request)
            )
        except AuthError as error:
            retry = error.retry_after_header
            headers = {"Retry-After": retry} if retry is not None else None
            raise ApiError(error.status, error.message, headers=headers) from None
        response = JSONResponse({"token": token, "signed_in": True, **session.to_json()})
        response.set_cookie(
            COOKIE,
            token,
            max_age=int(SESSION_TTL_S),
            httponly=True,
            samesite="strict",
            secure=self.secure_cookie,
            path="/",
        )
        return response

    async def logout(self, request: Request) -> Response:
        if not _same_origin(request):
            raise ApiError(403, "cross-origin request refused")
        self.sessions.logout(self._token(request))
        response = JSONResponse({"signed_in": False, "role": "observer", "name": None})
        response.delete_cookie(
            COOKIE, path="/", httponly=True, samesite="strict", secure=self.secure_cookie
        )
        return response

    # --- calls and injections ---------------------------------------------------------------

    async def call_vehicle(self, request: Request) -> Response:
        session = self._operator(request)
        kit = self._kit(request.path_params["vehicle"])
        body = await self._json(request, {"play": (str, type(None))}, required=("play",))
        play = body["play"]
        if play is not None and play not in kit.plays:
            raise ApiError(
                400,
                f"{kit.vehicle}'s playbook {kit.playbook} has no play {play!r}; its plays "
                f"are {', '.join(kit.plays)}",
            )
        result = await run_in_threadpool(
            self.send_call, session, _remote(request), play, vehicle=kit.vehicle
        )
        return JSONResponse(
            result, status_code=200 if all(result["acknowledged"].values()) else 202
        )

    async def call_team(self, request: Request) -> Response:
        session = self._operator(request)
        team = request.path_params["team"]
        members = self._team(team)
        body = await self._json(request, {"play": (str, type(None))}, required=("play",))
        play = body["play"]
        if play is not None:
            lacking = [m for m in members if play not in self.kits[m].plays]
            if lacking:
                raise ApiError(
                    400,
                    f"not every vehicle of team {team} has play {play!r} "
                    f"({', '.join(lacking)} lack it); the team's plays are "
                    f"{', '.join(self.team_plays(members)) or 'none'}",
                )
        result = await run_in_threadpool(self.send_call, session, _remote(request), play, team=team)
        return JSONResponse(
            result, status_code=200 if all(result["acknowledged"].values()) else 202
        )

    def send_call(
        self,
        session: Session,
        remote: str,
        play: str | None,
        *,
        vehicle: str | None = None,
        team: str | None = None,
    ) -> dict[str, Any]:
        """Send a call, log it with its author, wait for the acknowledgements."""
        backend = self.backend
        operator = backend.operator
        with backend.send_lock:
            call = operator.make_call(play, vehicle=vehicle, team=team, operator=session.operator)
            operator.send(call)
        by = self._attribution(session, remote)
        self._write("call-sent", {**call.body(), "console": by}, vehicle)
        members = operator.members(call)
        monitor = backend.monitor
        deadline = time.monotonic() + self.ack_timeout
        resend = time.monotonic() + RESEND_S
        acked = monitor.acknowledged(call, members)
        while not all(acked.values()) and time.monotonic() < deadline:
            monitor.wait_until(
                lambda m: all(m.acknowledged(call, members).values()),
                max(0.0, min(resend, deadline) - time.monotonic()),
            )
            acked = monitor.acknowledged(call, members)
            if not all(acked.values()) and time.monotonic() >= resend:
                with backend.send_lock:
                    operator.send(call)
                resend = time.monotonic() + RESEND_S
        target = {"vehicle": vehicle} if vehicle is not None else {"team": team}
        result = {
            "call_id": call.call_id,
            "play": play,
            "target": target,
            "members": list(members),
            "acknowledged": acked,
            "by": by,
        }
        what = play if play is not None else "cancel the play"
        where = vehicle if vehicle is not None else f"team {team}"
        self.live.add_activity(
            {
                "kind": "call",
                "message": f"{by['user']} ({by['role']}) called {what} on {where}",
                **result,
            }
        )
        return result

    async def inject(self, request: Request) -> Response:
        session = self._operator(request)
        kit = self._kit(request.path_params["vehicle"])
        body = await self._json(
            request, {"sensor": (str,), "value": (bool, type(None))}, required=("sensor", "value")
        )
        sensor, value = body["sensor"], body["value"]
        if sensor not in kit.sensors:
            raise ApiError(
                400,
                f"{kit.vehicle} has no sensor {sensor!r}; its sensors are "
                f"{', '.join(kit.sensors) or 'none'}",
            )
        current = self.live.vehicle(kit.vehicle)
        if not current["simulated"]:
            why = "has not been seen yet" if not current["seen"] else "is not simulated"
            raise ApiError(409, f"{kit.vehicle} {why}: faults are injected into simulated vehicles")
        result = await run_in_threadpool(
            self.send_injection, session, _remote(request), kit, sensor, value
        )
        return JSONResponse(result)

    def send_injection(
        self, session: Session, remote: str, kit: VehicleKit, sensor: str, value: bool | None
    ) -> dict[str, Any]:
        backend = self.backend
        with backend.send_lock:
            update = backend.operator.inject(
                kit.vehicle, {sensor: value}, operator=session.operator
            )
        by = self._attribution(session, remote)
        self._write("sensors-sent", {**update.body(), "console": by}, kit.vehicle)
        if sensor in kit.health_sensors:
            verb = {False: "failed", True: "restored", None: "released"}[value]
        else:
            verb = {True: "raised", False: "cleared", None: "released"}[value]
        result = {
            "vehicle": kit.vehicle,
            "sensor": sensor,
            "value": value,
            "by": by,
        }
        self.live.add_activity(
            {
                "kind": "injection",
                "message": f"{by['user']} ({by['role']}) {verb} {sensor} on {kit.vehicle}",
                **result,
            }
        )
        return result

    async def _keep_plays(self) -> None:
        """Give a restarted vehicle the play it last ran (:class:`PlayKeeper`): a call
        signed by the fleet's first operator, logged and shown as a restoration."""
        from playcall.fleet.script import PlayKeeper

        keeper = PlayKeeper(self.backend.monitor)
        robot = Session(
            "restore", "operator", "console", 0.0, float("inf"), self.backend.default_operator
        )
        while True:
            await asyncio.sleep(0.5)
            for vehicle, play in keeper.restarted():
                self.live.add_activity(
                    {
                        "kind": "call",
                        "message": f"{vehicle} restarted: its play {play} is called again",
                    }
                )
                try:
                    await run_in_threadpool(
                        self.send_call, robot, "restore", play, vehicle=vehicle
                    )
                except Exception as error:  # a failed restoration must not stop the console
                    message = f"restoring {play} on {vehicle} failed: {error}"
                    self.live.add_activity({"kind": "call", "message": message})

    async def _run_script(self) -> None:
        """Play the fleet file's ``script`` (its times are mission seconds)."""
        # signed by the fleet's first operator (the fleet key without operators:)
        robot = Session(
            "script", "operator", "fleet file", 0.0, float("inf"), self.backend.default_operator
        )
        for item in sorted(self.fleet.script, key=lambda c: c.at):
            while (ahead := item.at - self.backend.mission_time()) > 0:
                await asyncio.sleep(min(0.2, ahead / self.backend.time_scale))
            try:
                await run_in_threadpool(
                    self.send_call,
                    robot,
                    "fleet file",
                    item.play,
                    vehicle=item.vehicle,
                    team=item.team,
                )
            except Exception as error:  # a bad scripted call must not stop the console
                self.live.add_activity(
                    {"kind": "call", "message": f"the scripted call {item.play} failed: {error}"}
                )

    # --- design -----------------------------------------------------------------------

    async def playbooks(self, request: Request) -> Response:
        del request
        return JSONResponse(self.design.listing())

    async def playbook(self, request: Request) -> Response:
        ident = request.path_params["ident"]
        if ident not in self.design.entries:
            known = ", ".join(self.design.entries) or "none"
            raise ApiError(404, f"no playbook {ident!r}; the playbooks are {known}")
        return JSONResponse(await run_in_threadpool(self.design.analysis, ident))

    async def check_draft(self, request: Request) -> Response:
        if not _same_origin(request):
            raise ApiError(403, "cross-origin request refused")
        body = await self._json(request, {"yaml": (str,)}, required=("yaml",), limit=MAX_DRAFT_BODY)

        def run() -> dict[str, Any] | None:
            if not self.design.busy.acquire(blocking=False):
                return None
            try:
                return analyse_text(body["yaml"])
            finally:
                self.design.busy.release()

        try:
            result = await run_in_threadpool(run)
        except DraftError as error:
            raise ApiError(
                400, error.message, diagnostics=[diagnostic_json(d) for d in error.diagnostics]
            ) from None
        if result is None:
            raise ApiError(429, "another draft is being analysed; try again in a moment")
        return JSONResponse(result)

    # --- the WebSocket ------------------------------------------------------------------

    async def websocket(self, websocket: WebSocket) -> None:
        if not _same_origin(websocket):
            await websocket.close(code=1008, reason="cross-origin connection refused")
            return
        await websocket.accept()
        session = self.session_of(websocket)
        who = session.to_json() if session is not None else {"name": None, "role": "observer"}
        wake = asyncio.Event()
        loop = asyncio.get_running_loop()

        def listener() -> None:
            with contextlib.suppress(RuntimeError):  # the loop has closed
                loop.call_soon_threadsafe(wake.set)

        self.live.on_change(listener)
        try:
            snapshot, cursor = self.live.snapshot_and_cursor()
            await websocket.send_json(
                {
                    "type": "hello",
                    "fleet": self.fleet.name,
                    "session": who,
                    "mode": self.backend.mode,
                }
            )
            await websocket.send_json({"type": "snapshot", **snapshot})
            receiver = asyncio.create_task(self._ws_receive(websocket))
            sender = asyncio.create_task(self._ws_send(websocket, wake, cursor))
            done, pending = await asyncio.wait(
                {receiver, sender}, return_when=asyncio.FIRST_COMPLETED
            )
            for task in pending:
                task.cancel()
            for task in pending | done:
                with contextlib.suppress(asyncio.CancelledError, Exception):
                    await task
        except (WebSocketDisconnect, RuntimeError):
            pass
        finally:
            self.live.remove_listener(listener)
            if websocket.application_state == WebSocketState.CONNECTED:
                with contextlib.suppress(Exception):
                    await websocket.close()

    async def _ws_send(self, websocket: WebSocket, wake: asyncio.Event, cursor: Any) -> None:
        send: Callable[[Any], Awaitable[None]] = websocket.send_json
        while True:
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(wake.wait(), WS_HEARTBEAT_S)
            wake.clear()
            messages = self.live.changes(cursor)
            for message in messages:
                await send(message)
            if not messages:
                await send({"type": "tick", "time": round(self.backend.mission_time(), 3)})
            await asyncio.sleep(WS_MIN_INTERVAL_S)

    async def _ws_receive(self, websocket: WebSocket) -> None:
        while True:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                return
            text = message.get("text")
            if text is None:
                await websocket.send_json({"type": "error", "message": "send JSON text messages"})
                continue
            if len(text) > MAX_WS_MESSAGE:
                await websocket.send_json({"type": "error", "message": "message too large"})
                continue
            try:
                data = _loads(text)
            except json.JSONDecodeError as error:
                await websocket.send_json(
                    {"type": "error", "message": f"not valid JSON: {error.msg}"}
                )
                continue
            except _BadJson as error:
                await websocket.send_json({"type": "error", "message": f"not acceptable: {error}"})
                continue
            kind = data.get("type") if isinstance(data, dict) else None
            if kind == "ping":
                await websocket.send_json(
                    {"type": "pong", "time": round(self.backend.mission_time(), 3)}
                )
            elif kind == "snapshot":
                await websocket.send_json({"type": "snapshot", **self.live.snapshot()})
            else:
                await websocket.send_json(
                    {
                        "type": "error",
                        "message": 'unknown message; send {"type": "ping"} or '
                        '{"type": "snapshot"} (calls are made over HTTP)',
                    }
                )


def create_app(backend: ConsoleBackend, **options: Any) -> Starlette:
    """The console's ASGI app over ``backend`` (see :class:`Console` for the options)."""
    return Console(backend, **options).app


__all__ = ["ApiError", "Console", "create_app"]
