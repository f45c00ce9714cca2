"""playcall.console: the operator console in a browser (docs/console.md).

* :mod:`playcall.console.backend`: the fleet behind the console (simulated in this
  process, optionally faster than real time, or over Zenoh);
* :mod:`playcall.console.live`: the live picture (statuses, trails, timelines, alerts);
* :mod:`playcall.console.auth`: operators and observers, sessions;
* :mod:`playcall.console.design`: the design view's tables, specification, explanation;
* :mod:`playcall.console.app`: the Starlette application (HTTP API, WebSocket, pages);
* :mod:`playcall.console.openapi`: its OpenAPI document;
* :mod:`playcall.console.server`: serving it with uvicorn;
* ``playcall console`` itself is :mod:`playcall.cli.console`.
"""
