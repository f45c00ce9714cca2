"""``python -m playcall.cli.vehicle``: one vehicle's agent, the process the fleet runner
spawns per vehicle (:class:`playcall.fleet.runner.ProcessFleet`). The same command as
``playcall vehicle``, with its options and exit codes, loading nothing of the other
commands."""

from __future__ import annotations


def run() -> None:  # pragma: no cover - exercised through the fleet's subprocesses
    """Run ``playcall vehicle`` with this process's arguments."""
    from playcall.cli._common import guarded
    from playcall.cli.fleet import vehicle_command

    guarded(lambda: vehicle_command.main(prog_name="python -m playcall.cli.vehicle"))


if __name__ == "__main__":  # pragma: no cover
    run()
