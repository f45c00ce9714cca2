"""The mission log: WAL, durable commits (a killed writer loses nothing it committed),
per-writer sequence numbers, idempotent inserts, and the replay command."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
from contextlib import closing
from pathlib import Path

import pytest
from click.testing import CliRunner

from playcall.cli import main
from playcall.fleet.missionlog import MissionLog, Record, read_records, replay
from playcall.runtime.symbolic import make_executor
from playcall.sim.continuous import Stepper
from tests.test_fleet_helpers import isr_controller


def test_wal_and_synchronous(tmp_path: Path) -> None:
    for level, number in (("NORMAL", 1), ("FULL", 2)):
        path = tmp_path / f"{level}.db"
        with MissionLog(path, synchronous=level) as log:  # type: ignore[arg-type]
            assert log._connection().execute("PRAGMA journal_mode").fetchone()[0] == "wal"
            assert log._connection().execute("PRAGMA synchronous").fetchone()[0] == number


def test_sequence_numbers_and_idempotent_insert(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    with MissionLog(path, clock=lambda: 12.5) as log:
        a = log.write("uav-1", "b1", "call", {"x": 1}, vehicle="uav-1")
        b = log.write("uav-1", "b1", "sensors", {"x": 2}, vehicle="uav-1")
        c = log.write("uav-1", "b2", "boot", {}, vehicle="uav-1")
        d = log.write("operator:o", "o", "call-sent", {})
        assert [r.seq for r in (a, b, c, d)] == [0, 1, 0, 0]
        assert a.ts_ms == 12500
        assert not log.insert(a)  # already there
        assert log.insert(Record(1, "uav-2", "b9", 0, "boot", {"y": 1}, "uav-2"))
    records = read_records([path])
    assert [(r.source, r.boot, r.seq, r.kind) for r in records] == [
        ("uav-1", "b1", 0, "call"),
        ("uav-1", "b1", 1, "sensors"),
        ("uav-1", "b2", 0, "boot"),
        ("operator:o", "o", 0, "call-sent"),
        ("uav-2", "b9", 0, "boot"),
    ]
    assert records[0].data == {"x": 1}
    # two files with the same records: each record once
    assert len(read_records([path, path])) == 5
    assert Record.from_json(records[0].to_json()).seq == 0


def test_committed_records_survive_a_killed_writer(tmp_path: Path) -> None:
    path = tmp_path / "killed.db"
    script = textwrap.dedent(
        f"""
        import os, signal
        from playcall.fleet.missionlog import MissionLog
        log = MissionLog({str(path)!r})
        for k in range(200):
            log.write("uav-1", "boot", "sensors", {{"k": k}}, vehicle="uav-1")
        os.kill(os.getpid(), signal.SIGKILL)
        """
    )
    done = subprocess.run([sys.executable, "-c", script], timeout=60, check=False)
    assert done.returncode == -signal.SIGKILL
    with closing(sqlite3.connect(path)) as conn:
        count = conn.execute("SELECT count(*), max(seq) FROM events").fetchone()
    assert count == (200, 199)


def test_several_processes_write_one_log(tmp_path: Path) -> None:
    path = tmp_path / "shared.db"
    MissionLog(path).close()
    script = textwrap.dedent(
        """
        import sys
        from playcall.fleet.missionlog import MissionLog
        with MissionLog(sys.argv[1]) as log:
            for k in range(100):
                log.write(sys.argv[2], "b", "sensors", {"k": k})
        """
    )
    procs = [
        subprocess.Popen([sys.executable, "-c", script, str(path), f"uav-{n}"]) for n in range(3)
    ]
    for proc in procs:
        assert proc.wait(timeout=60) == 0
    records = read_records([path])
    assert len(records) == 300
    for n in range(3):
        assert [r.seq for r in records if r.source == f"uav-{n}"] == list(range(100))


def _write_run(path: Path) -> None:
    controller = isr_controller()
    stepper = Stepper(controller)
    with MissionLog(path) as log:
        digest = log.add_controller(controller)
        log.write("uav-1", "b", "boot", {"controller": digest}, vehicle="uav-1")
        record = stepper.reset()
        log.write("uav-1", "b", "reset", record.to_json(), vehicle="uav-1", step=0)
        stepper.set_play("TrackTargetBC")
        for reason in ("call", "arrival"):
            record = stepper.step(reason)
            log.write(
                "uav-1", "b", "transition", record.to_json(), vehicle="uav-1", step=record.step
            )
        stepper.set_sensors({"Fuel": False})
        record = stepper.step("sensors")
        log.write("uav-1", "b", "transition", record.to_json(), vehicle="uav-1", step=record.step)


def test_replay_command(tmp_path: Path) -> None:
    path = tmp_path / "run.db"
    _write_run(path)
    result = replay([path])
    assert result.ok and result.transitions == 3 and result.boots == 1
    runner = CliRunner()
    ok = runner.invoke(main, ["replay", str(path)])
    assert ok.exit_code == 0, ok.output
    assert "replay OK: 3 transitions of 1 vehicle in 1 run reproduced exactly" in ok.output
    as_json = runner.invoke(main, ["replay", str(path), "--format", "json"])
    assert as_json.exit_code == 0 and '"ok": true' in as_json.output
    # a log whose inputs the executor would answer differently
    with closing(sqlite3.connect(path)) as conn, conn:
        row = conn.execute(
            "SELECT id, data FROM events WHERE kind='transition' ORDER BY id"
        ).fetchone()
        conn.execute(
            "UPDATE events SET data = ? WHERE id = ?",
            (row[1].replace('"region":2', '"region":3'), row[0]),
        )
    bad = runner.invoke(main, ["replay", str(path)])
    assert bad.exit_code == 1
    assert "replay DIVERGES at uav-1 (boot b) step 1" in bad.output
    assert "values" in bad.output


def test_replay_of_missing_or_foreign_files(tmp_path: Path) -> None:
    runner = CliRunner()
    missing = runner.invoke(main, ["replay", str(tmp_path / "none.db")])
    assert missing.exit_code == 2 and "mission log not found" in missing.output
    other = tmp_path / "other.db"
    with closing(sqlite3.connect(other)) as conn:
        conn.execute("CREATE TABLE t (x)")
    foreign = runner.invoke(main, ["replay", str(other)])
    assert foreign.exit_code == 2 and "not a playcall mission log" in foreign.output


def test_replay_needs_the_logged_controller(tmp_path: Path) -> None:
    path = tmp_path / "nocontroller.db"
    with MissionLog(path) as log:
        log.write("uav-1", "b", "boot", {"controller": "abc"}, vehicle="uav-1")
    result = replay([path])
    assert not result.ok and result.divergence is not None
    assert "controller abc is not in the log" in result.divergence.what


def test_replay_reports_executor_errors(tmp_path: Path) -> None:
    path = tmp_path / "badinputs.db"
    controller = isr_controller()
    with MissionLog(path) as log:
        digest = log.add_controller(controller)
        log.write("uav-1", "b", "boot", {"controller": digest}, vehicle="uav-1")
        inputs = make_executor(controller).default_initial_inputs()
        log.write("uav-1", "b", "reset", {"inputs": {**inputs, "Bogus": 1}}, vehicle="uav-1")
    result = replay([path])
    assert result.divergence is not None and "refuses" in result.divergence.what


@pytest.mark.skipif(not hasattr(os, "fork"), reason="POSIX")
def test_log_file_is_readable_while_being_written(tmp_path: Path) -> None:
    path = tmp_path / "live.db"
    with MissionLog(path) as log:
        log.write("uav-1", "b", "boot", {}, vehicle="uav-1")
        assert len(read_records([path])) == 1  # a reader sees committed records at once
        log.write("uav-1", "b", "stop", {}, vehicle="uav-1")
        assert len(read_records([path])) == 2


def _beside(path: Path) -> list[str]:
    """The files of the log's directory that belong to the log."""
    return sorted(p.name for p in path.parent.iterdir() if p.name.startswith(path.name))


def _journal_mode(path: Path) -> str:
    with closing(sqlite3.connect(f"{path.as_uri()}?mode=ro", uri=True)) as conn:
        return str(conn.execute("PRAGMA journal_mode").fetchone()[0])


def test_a_closed_log_is_one_file_and_reading_it_leaves_nothing(tmp_path: Path) -> None:
    path = tmp_path / "run.db"
    _write_run(path)
    assert _beside(path) == ["run.db"]
    assert _journal_mode(path) == "delete"
    assert replay([path]).ok and len(read_records([path])) == 5
    assert CliRunner().invoke(main, ["replay", str(path)]).exit_code == 0
    assert _beside(path) == ["run.db"]
    with MissionLog(path) as log:  # a new writer: WAL again while it writes
        assert log._connection().execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        log.write("uav-1", "b2", "boot", {}, vehicle="uav-1")
        assert "run.db-wal" in _beside(path)
    assert _beside(path) == ["run.db"] and len(read_records([path])) == 6


def test_the_last_of_several_writers_leaves_one_file(tmp_path: Path) -> None:
    path = tmp_path / "shared.db"
    first, second = MissionLog(path), MissionLog(path)
    first.write("uav-1", "b", "boot", {}, vehicle="uav-1")
    second.write("uav-2", "b", "boot", {}, vehicle="uav-2")
    first.close()  # the other writer is still at work: its WAL stays
    assert _beside(path) == ["shared.db", "shared.db-shm", "shared.db-wal"]
    second.write("uav-2", "b", "stop", {}, vehicle="uav-2")
    assert len(read_records([path])) == 3  # a reader of a live log sees everything
    second.close()
    assert _beside(path) == ["shared.db"]
    assert [(r.source, r.kind) for r in read_records([path])] == [
        ("uav-1", "boot"),
        ("uav-2", "boot"),
        ("uav-2", "stop"),
    ]


def test_a_wal_log_without_its_wal_is_read_without_leaving_files(tmp_path: Path) -> None:
    """A log closed by an older writer stays in WAL mode (the header says so) with no
    -wal beside it: a read-only reader must not create -wal and -shm."""
    path = tmp_path / "old.db"
    _write_run(path)
    with closing(sqlite3.connect(path)) as conn:
        assert conn.execute("PRAGMA journal_mode = WAL").fetchone()[0] == "wal"
    assert _beside(path) == ["old.db"] and path.read_bytes()[18:20] == b"\x02\x02"
    assert replay([path]).ok and len(read_records([path])) == 5
    assert _beside(path) == ["old.db"]


def test_fleet_and_replay_leave_only_the_log(tmp_path: Path) -> None:
    from playcall.cli import main
    from tests.test_fleet_helpers import write_fleet

    fleet = write_fleet(tmp_path, extra="script:\n  - {at: 0.2, call: SearchForest, team: all}\n")
    log = tmp_path / "logs" / "mission.db"
    runner = CliRunner()
    ran = runner.invoke(main, ["fleet", str(fleet), "--duration", "1.5", "--log", str(log)])
    assert ran.exit_code == 0, ran.output
    assert _beside(log) == ["mission.db"]
    replayed = runner.invoke(main, ["replay", str(log)])
    assert replayed.exit_code == 0, replayed.output
    assert _beside(log) == ["mission.db"]
