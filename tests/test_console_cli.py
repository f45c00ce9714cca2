"""``playcall console``: usage errors, a port in use, and a real run in a subprocess
(served on a free loopback port, answering HTTP and the WebSocket, playing the fleet
file's script, stopping cleanly on SIGINT and SIGTERM)."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx2
import pytest
from click.testing import CliRunner
from websockets.sync.client import connect

from playcall.cli import main
from playcall.fleet.missionlog import read_records
from tests.test_console_helpers import KEY, console_fleet

START_TIMEOUT = 60.0


def test_help() -> None:
    result = CliRunner().invoke(main, ["console", "--help"])
    assert result.exit_code == 0
    for option in (
        "--port",
        "--host",
        "--zenoh",
        "--time-scale",
        "--design",
        "--script",
        "--trust-proxy",
        "--cookie-secure",
    ):
        assert option in result.output


def test_usage_errors(tmp_path: Path) -> None:
    fleet = console_fleet(tmp_path)
    runner = CliRunner()
    result = runner.invoke(main, ["console", str(fleet), "--zenoh", "--time-scale", "2"])
    assert result.exit_code == 2 and "--time-scale goes with --embedded" in result.output
    result = runner.invoke(main, ["console", str(fleet), "--connect", "tcp/127.0.0.1:1"])
    assert result.exit_code == 2 and "--zenoh" in result.output
    result = runner.invoke(main, ["console", str(fleet), "--time-scale", "500"])
    assert result.exit_code == 2
    missing = runner.invoke(main, ["console", str(tmp_path / "nope.yaml")])
    assert missing.exit_code == 2
    for bad in ("proxy.example", "127.0.0.1,10.0.0.0/33", "*"):
        result = runner.invoke(main, ["console", str(fleet), "--trust-proxy", bad])
        assert result.exit_code == 2, result.output
        assert "is not an IP address or network" in result.output
        assert "Traceback" not in result.output


def test_a_port_in_use_is_a_clear_error(tmp_path: Path) -> None:
    fleet = console_fleet(tmp_path)
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        result = CliRunner().invoke(main, ["console", str(fleet), "--port", str(port)])
    assert result.exit_code == 2
    assert f"cannot listen on 127.0.0.1:{port}" in result.output
    assert "--port" in result.output


def _start(args: list[str], cwd: Path) -> tuple[subprocess.Popen[str], str]:
    process = subprocess.Popen(
        [sys.executable, "-m", "playcall.cli", "console", *args],
        cwd=cwd,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    assert process.stdout is not None
    deadline = time.monotonic() + START_TIMEOUT
    lines: list[str] = []
    while time.monotonic() < deadline:
        line = process.stdout.readline()
        if not line:
            break
        lines.append(line)
        if line.startswith("console: http://"):
            return process, line.split()[1].rstrip("/")
    process.kill()
    _, err = process.communicate(timeout=10)
    raise AssertionError(f"the console did not start: {''.join(lines)}{err}")


@pytest.mark.slow
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_serving_in_a_subprocess(tmp_path: Path, stop: signal.Signals) -> None:
    fleet = console_fleet(tmp_path)
    log = tmp_path / "console.db"
    process, url = _start(
        [str(fleet), "--port", "0", "--time-scale", "4", "--log", str(log), "--script"], tmp_path
    )
    try:
        assert url.startswith("http://127.0.0.1:")
        with httpx2.Client(base_url=url, timeout=10) as client:
            assert client.get("/api/health").json() == {
                "ok": True,
                "fleet": "console-test",
                "mode": "embedded",
            }
            assert "console.js" in client.get("/").text
            # the fleet file's script calls SearchForest on uav-3 at 0.5 mission seconds
            deadline = time.monotonic() + 20
            while time.monotonic() < deadline:
                activity = client.get("/api/activity").json()
                if activity:
                    break
                time.sleep(0.1)
            assert activity[0]["by"] == {
                "user": "script",
                "role": "operator",
                "operator": "operator",
                "remote": "fleet file",
            }
            # no --trust-proxy: a forwarded address from loopback is not believed
            forged = {"X-Forwarded-For": "203.0.113.7"}
            body = {"role": "operator", "key": KEY, "name": "cli"}
            login = client.post("/api/login", json=body, headers=forged)
            assert login.status_code == 200 and login.json()["remote"] == "127.0.0.1"
            assert "secure" not in login.headers["set-cookie"].lower()
            call = client.post(
                "/api/vehicles/uav-1/call", json={"play": "TrackTargetBC"}, headers=forged
            )
            assert call.status_code == 200 and call.json()["acknowledged"] == {"uav-1": True}
            rebinding = client.get("/api/state", headers={"Host": "attacker.example"})
            assert rebinding.status_code == 400
        ws_url = url.replace("http://", "ws://") + "/api/ws"
        with connect(ws_url, open_timeout=10, close_timeout=5) as ws:
            hello = json.loads(ws.recv(timeout=10))
            assert hello["type"] == "hello" and hello["fleet"] == "console-test"
            snapshot = json.loads(ws.recv(timeout=10))
            assert snapshot["type"] == "snapshot"
            ws.send(json.dumps({"type": "ping"}))
            for _ in range(200):
                if json.loads(ws.recv(timeout=10))["type"] == "pong":
                    break
            else:
                raise AssertionError("no pong")
    finally:
        process.send_signal(stop)
        try:
            _, err = process.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
            _, err = process.communicate(timeout=10)
            raise AssertionError(f"the console did not stop: {err}") from None
    assert process.returncode == 0, err
    assert "console: stopped" in err
    sent = [r.data for r in read_records([log]) if r.kind == "call-sent"]
    assert {s["console"]["user"] for s in sent} == {"script", "cli"}
    assert {s["console"]["remote"] for s in sent} == {"fleet file", "127.0.0.1"}
