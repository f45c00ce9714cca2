"""The console's OpenAPI 3.1 document (served at ``/api/openapi.json``), written by hand.

The WebSocket ``/api/ws`` cannot be described by OpenAPI; its path says so and
docs/console.md gives its messages.
"""

from __future__ import annotations

from typing import Any

from playcall import __version__

JSON = "application/json"


def _ref(name: str) -> dict[str, str]:
    return {"$ref": f"#/components/schemas/{name}"}


def _json(schema: dict[str, Any], description: str) -> dict[str, Any]:
    return {"description": description, "content": {JSON: {"schema": schema}}}


def _errors(*codes: int) -> dict[str, Any]:
    text = {
        400: "Invalid input (bad JSON, unknown field, unknown play or sensor)",
        401: "Not signed in, or a wrong operator key",
        403: "Not allowed: an observer, or a cross-origin request",
        404: "Unknown vehicle, team or playbook",
        409: "Not possible now (the vehicle is not simulated, or not seen yet)",
        413: "Body too large",
        415: "The body is not application/json",
        429: "Too many attempts, or busy (Retry-After: seconds to wait)",
    }
    return {str(c): _json(_ref("Error"), text[c]) for c in codes}


def _body(schema: dict[str, Any], example: dict[str, Any]) -> dict[str, Any]:
    return {"required": True, "content": {JSON: {"schema": schema, "example": example}}}


def _param(name: str, description: str, where: str = "path") -> dict[str, Any]:
    return {
        "name": name,
        "in": where,
        "required": where == "path",
        "description": description,
        "schema": {"type": "integer", "minimum": 0} if name == "after" else {"type": "string"},
    }


AFTER = _param("after", "Only items numbered this and later (default 0: all kept)", "query")
NULLABLE_STRING = {"type": ["string", "null"]}

SCHEMAS: dict[str, Any] = {
    "Error": {
        "type": "object",
        "required": ["error"],
        "properties": {
            "error": {"type": "string", "description": "What is wrong and how to fix it"},
            "diagnostics": {"type": "array", "items": {"type": "object"}},
        },
    },
    "Login": {
        "type": "object",
        "required": ["role"],
        "additionalProperties": False,
        "properties": {
            "role": {"enum": ["operator", "observer"]},
            "key": {
                **NULLABLE_STRING,
                "description": "An operator's key: its own (the fleet file's operators:), "
                "else the fleet's operator key",
            },
            "name": {
                **NULLABLE_STRING,
                "maxLength": 64,
                "description": "The operator's name when the fleet file lists operators "
                "(required then); otherwise a label shown in the log",
            },
        },
    },
    "Session": {
        "type": "object",
        "properties": {
            "signed_in": {"type": "boolean"},
            "role": {"enum": ["operator", "observer"]},
            "name": NULLABLE_STRING,
            "remote": {"type": "string"},
            "token": {
                "type": "string",
                "description": "Only in the sign-in answer; also set as the cookie "
                "playcall_console. Send it as `Authorization: Bearer TOKEN` or the cookie.",
            },
        },
    },
    "CallRequest": {
        "type": "object",
        "required": ["play"],
        "additionalProperties": False,
        "properties": {"play": {**NULLABLE_STRING, "description": "null cancels the play"}},
    },
    "CallResult": {
        "type": "object",
        "properties": {
            "call_id": {"type": "string"},
            "play": NULLABLE_STRING,
            "target": {"type": "object"},
            "members": {"type": "array", "items": {"type": "string"}},
            "acknowledged": {"type": "object", "additionalProperties": {"type": "boolean"}},
            "by": _ref("Attribution"),
        },
    },
    "Attribution": {
        "type": "object",
        "properties": {
            "user": {"type": "string"},
            "role": {"type": "string"},
            "remote": {"type": "string"},
        },
    },
    "SensorRequest": {
        "type": "object",
        "required": ["sensor", "value"],
        "additionalProperties": False,
        "properties": {
            "sensor": {"type": "string"},
            "value": {
                "type": ["boolean", "null"],
                "description": "health sensor: false fails it, true restores it; mission "
                "sensor: true raises it, false clears it; null releases an override",
            },
        },
    },
    "SensorResult": {
        "type": "object",
        "properties": {
            "vehicle": {"type": "string"},
            "sensor": {"type": "string"},
            "value": {"type": ["boolean", "null"]},
            "by": _ref("Attribution"),
        },
    },
    "Vehicle": {
        "type": "object",
        "description": "A vehicle's live status",
        "properties": {
            "vehicle": {"type": "string"},
            "version": {"type": "integer"},
            "link": {"enum": ["unseen", "up", "lost"]},
            "boot": NULLABLE_STRING,
            "boots": {"type": "integer"},
            "seen": {"type": "boolean"},
            "play": NULLABLE_STRING,
            "goal": {**NULLABLE_STRING, "description": "The region the controller chose"},
            "region": {**NULLABLE_STRING, "description": "The region the vehicle is in"},
            "behaviors": {"type": "array", "items": {"type": "string"}},
            "sensors": {"type": "object", "additionalProperties": {"type": "boolean"}},
            "failed": {"type": "array", "items": {"type": "string"}},
            "contingency": NULLABLE_STRING,
            "fallback": {"type": "boolean"},
            "fsa_state": {"type": ["integer", "null"]},
            "step": {"type": ["integer", "null"]},
            "events": {"type": "array", "items": {"type": "string"}},
            "last_call": NULLABLE_STRING,
            "simulated": {"type": "boolean"},
            "position": {"type": ["array", "null"], "items": {"type": "number"}},
            "fuel": {"type": ["number", "null"], "description": "Fraction of the tank"},
            "storage": {"type": ["number", "null"]},
            "sim_time": {"type": ["number", "null"]},
        },
    },
    "Sample": {
        "type": "object",
        "description": "One timeline sample: what changed at mission time t",
        "properties": {
            "n": {"type": "integer"},
            "t": {"type": "number"},
            "play": NULLABLE_STRING,
            "sensors": {"type": "object"},
            "behaviors": {"type": "array", "items": {"type": "string"}},
            "region": NULLABLE_STRING,
            "goal": NULLABLE_STRING,
            "fsa_state": {"type": ["integer", "null"]},
            "fallback": {"type": "boolean"},
        },
    },
    "Alert": {
        "type": "object",
        "properties": {
            "id": {"type": "integer"},
            "t": {"type": "number"},
            "ts_ms": {"type": "integer"},
            "vehicle": NULLABLE_STRING,
            "kind": {
                "enum": [
                    "health-failed",
                    "health-restored",
                    "contingency",
                    "contingency-over",
                    "assumption",
                    "fallback",
                    "resynchronized",
                    "lost",
                    "found",
                ]
            },
            "level": {"enum": ["danger", "warning", "info"]},
            "message": {"type": "string"},
        },
    },
    "Activity": {
        "type": "object",
        "properties": {
            "id": {"type": "integer"},
            "t": {"type": "number"},
            "kind": {"enum": ["call", "injection"]},
            "message": {"type": "string"},
            "by": _ref("Attribution"),
        },
    },
    "Snapshot": {
        "type": "object",
        "properties": {
            "version": {"type": "integer"},
            "time": {"type": "number"},
            "vehicles": {"type": "array", "items": _ref("Vehicle")},
            "timelines": {"type": "object", "additionalProperties": {"type": "array"}},
            "trails": {"type": "object", "additionalProperties": {"type": "array"}},
            "alerts": {"type": "array", "items": _ref("Alert")},
            "activity": {"type": "array", "items": _ref("Activity")},
        },
    },
    "Fleet": {
        "type": "object",
        "description": "The fleet: vehicles with their plays and sensors, teams, the map",
    },
    "Analysis": {
        "type": "object",
        "description": "A playbook's tables, GR(1) specification (docs/spec-json.md), "
        "realizability and, when unrealizable, the explanation (core, counter-play, "
        "suggestions)",
        "properties": {
            "name": {"type": "string"},
            "tables": {"type": "object"},
            "spec": {"type": "object"},
            "realizable": {"type": "boolean"},
            "explanation": {"type": ["object", "null"]},
        },
    },
}


def openapi_document(fleet: str) -> dict[str, Any]:
    vehicle = _param("vehicle", "A vehicle ID of the fleet")
    call_example = {"play": "TrackTargetBC"}

    def get(summary: str, schema: dict[str, Any], *errors: int, **extra: Any) -> dict[str, Any]:
        return {
            "get": {
                "summary": summary,
                "responses": {"200": _json(schema, "OK"), **_errors(*errors)},
                **extra,
            }
        }

    paths: dict[str, Any] = {
        "/api/health": get("Liveness of the console", {"type": "object"}),
        "/api/openapi.json": get("This document", {"type": "object"}),
        "/api/session": get("Who this client is (observer when not signed in)", _ref("Session")),
        "/api/login": {
            "post": {
                "summary": "Sign in as an operator (with its name and key) or an observer",
                "requestBody": _body(
                    _ref("Login"), {"role": "operator", "key": "...", "name": "alice"}
                ),
                "responses": {
                    "200": _json(_ref("Session"), "Signed in; sets the session cookie"),
                    **_errors(400, 401, 403, 415, 429),
                },
            }
        },
        "/api/logout": {
            "post": {
                "summary": "Sign out (forget the session)",
                "responses": {"200": _json(_ref("Session"), "Signed out"), **_errors(403)},
            }
        },
        "/api/fleet": get("The fleet, its vehicles' plays and sensors, teams, map", _ref("Fleet")),
        "/api/state": get("Everything live: vehicles, timelines, trails, alerts", _ref("Snapshot")),
        "/api/vehicles": get("Every vehicle's status", {"type": "array", "items": _ref("Vehicle")}),
        "/api/vehicles/{vehicle}": get(
            "One vehicle's status and kit", _ref("Vehicle"), 404, parameters=[vehicle]
        ),
        "/api/vehicles/{vehicle}/timeline": get(
            "One vehicle's timeline samples, lanes and trail",
            {"type": "object", "properties": {"samples": {"items": _ref("Sample")}}},
            400,
            404,
            parameters=[vehicle, AFTER],
        ),
        "/api/vehicles/{vehicle}/call": {
            "post": {
                "summary": "Call a play on a vehicle (operators only)",
                "parameters": [vehicle],
                "requestBody": _body(_ref("CallRequest"), call_example),
                "responses": {
                    "200": _json(_ref("CallResult"), "Called and acknowledged"),
                    "202": _json(_ref("CallResult"), "Called, not acknowledged in time"),
                    **_errors(400, 401, 403, 404, 413, 415),
                },
            }
        },
        "/api/teams/{team}/call": {
            "post": {
                "summary": "Call a play on every vehicle of a team (operators only)",
                "parameters": [_param("team", "A team of the fleet")],
                "requestBody": _body(_ref("CallRequest"), call_example),
                "responses": {
                    "200": _json(_ref("CallResult"), "Called and acknowledged by all"),
                    "202": _json(_ref("CallResult"), "Called, not all acknowledged in time"),
                    **_errors(400, 401, 403, 404, 413, 415),
                },
            }
        },
        "/api/vehicles/{vehicle}/sensors": {
            "post": {
                "summary": "Inject a sensor reading into a simulated vehicle (operators only)",
                "parameters": [vehicle],
                "requestBody": _body(_ref("SensorRequest"), {"sensor": "Fuel", "value": False}),
                "responses": {
                    "200": _json(_ref("SensorResult"), "Sent"),
                    **_errors(400, 401, 403, 404, 409, 413, 415),
                },
            }
        },
        "/api/alerts": get(
            "Alerts", {"type": "array", "items": _ref("Alert")}, 400, parameters=[AFTER]
        ),
        "/api/team": get(
            "The team coordinator's picture of the team constraints (docs/team.md): who "
            "holds each shared region and who waits for it, each coverage indicator, the "
            "safe fallback, the team alerts; in a console joined with --connect, the status "
            "the fleet's coordinator publishes, with `remote` (received, stale, rejected)",
            {"type": "object"},
            404,
        ),
        "/api/activity": get(
            "Calls and injections made through the console, with who made them",
            {"type": "array", "items": _ref("Activity")},
            400,
            parameters=[AFTER],
        ),
        "/api/playbooks": get("The playbooks of the design view", {"type": "array"}),
        "/api/playbooks/{ident}": get(
            "A playbook's tables, specification, realizability, explanation",
            _ref("Analysis"),
            404,
            parameters=[_param("ident", "A playbook ID from /api/playbooks")],
        ),
        "/api/playbooks/check": {
            "post": {
                "summary": "Analyse a draft playbook given as YAML text",
                "requestBody": _body(
                    {
                        "type": "object",
                        "required": ["yaml"],
                        "properties": {"yaml": {"type": "string"}},
                    },
                    {"yaml": "playbook: draft\n..."},
                ),
                "responses": {
                    "200": _json(_ref("Analysis"), "Analysed"),
                    **_errors(400, 403, 413, 415, 429),
                },
            }
        },
        "/api/ws": {
            "get": {
                "summary": "WebSocket: the live feed (see docs/console.md)",
                "description": "Upgrade to a WebSocket. The server sends `hello`, then "
                "`snapshot`, then `vehicle`, `alert`, `activity` and `tick` messages; the "
                "client may send `ping` and `snapshot`. Read-only: calls are made over HTTP.",
                "responses": {"101": {"description": "Switching protocols"}},
            }
        },
    }
    return {
        "openapi": "3.1.0",
        "info": {
            "title": f"playcall console ({fleet})",
            "version": __version__,
            "description": "Call plays and watch the team react. Operators sign in with the "
            "fleet's operator key; observers see everything and can call nothing.",
        },
        "paths": paths,
        "components": {
            "schemas": SCHEMAS,
            "securitySchemes": {
                "session": {"type": "apiKey", "in": "cookie", "name": "playcall_console"},
                "bearer": {"type": "http", "scheme": "bearer"},
            },
        },
    }


__all__ = ["openapi_document"]
