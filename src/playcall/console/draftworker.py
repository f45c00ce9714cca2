"""The worker process of the console's draft check (:func:`playcall.console.design.
analyse_text`): ``python -m playcall.console.draftworker``.

It reads one JSON request on standard input, ``{"text": YAML, "source": NAME,
"cpu_seconds": N}``, limits its own CPU time to N seconds (RLIMIT_CPU: the kernel stops
it with SIGXCPU when they are used up), checks the draft and writes one JSON answer on
standard output: ``{"outcome": "ok", "analysis": ...}``, ``{"outcome": "invalid",
"diagnostics": [...]}`` or ``{"outcome": "error", "error": TEXT}`` (a bug). A draft comes
from anyone who can reach the console, so it is never checked in the console's own
process.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any


def _limit_cpu(seconds: float) -> None:
    try:
        import resource
    except ImportError:  # pragma: no cover - not POSIX: only the console's deadline holds
        return
    used = resource.getrusage(resource.RUSAGE_SELF)
    soft = math.ceil(used.ru_utime + used.ru_stime + max(seconds, 0.1))
    _, hard = resource.getrlimit(resource.RLIMIT_CPU)
    if hard != resource.RLIM_INFINITY:
        soft = min(soft, hard)
    resource.setrlimit(resource.RLIMIT_CPU, (soft, hard))


def main() -> int:
    request = json.loads(sys.stdin.buffer.read().decode("utf-8"))
    _limit_cpu(float(request["cpu_seconds"]))
    from playcall.console.design import analyse, diagnostic_json
    from playcall.errors import InputError
    from playcall.playbook.loader import parse_playbook

    answer: dict[str, Any]
    out, sys.stdout = sys.stdout, sys.stderr  # nothing but the answer on standard output
    try:
        playbook = parse_playbook(str(request["text"]), str(request["source"]))
        answer = {"outcome": "ok", "analysis": analyse(playbook)}
    except InputError as error:
        answer = {
            "outcome": "invalid",
            "diagnostics": [diagnostic_json(d) for d in error.diagnostics],
        }
    except Exception as error:  # a bug: the console answers 500 with it
        answer = {"outcome": "error", "error": f"{type(error).__name__}: {error}"}
    finally:
        sys.stdout = out
    out.write(json.dumps(answer))
    out.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
