"""The ROS 2 side of a running fleet, for ``playcall fleet --foxglove [PORT] --ros2``.

:func:`open_views` starts what was asked for on a fleet runner (embedded or Zenoh;
anything with ``fleet``, ``monitor``, ``bus`` and ``script``): the Foxglove live view
(:mod:`playcall.ros2.foxglove_view`) and the DDS bridge (:mod:`playcall.ros2.dds_bridge`),
before the runner starts its vehicles, so that a port in use or a missing package stops
the command (exit code 2) before anything flies, and so that they see every state.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass
class Views:
    """What :func:`open_views` started; :meth:`close` stops them (before the runner)."""

    started: list[Any] = field(default_factory=list)
    lines: list[str] = field(default_factory=list)

    def close(self) -> None:
        for view in reversed(self.started):
            view.close()
        self.started.clear()


def open_views(runner: Any, *, foxglove_port: int | None, ros2: bool) -> Views:
    """Start the Foxglove view on ``foxglove_port`` (None: none) and, with ``ros2``, the
    DDS bridge; the lines say where they are (for the terminal)."""
    views = Views()
    try:
        if foxglove_port is not None:
            from playcall.ros2.foxglove_view import FoxgloveView

            view = FoxgloveView(
                runner.fleet,
                runner.monitor,
                port=foxglove_port,
                mission_time=lambda: runner.script.mission_time or 0.0,
            ).start()
            views.started.append(view)
            views.lines.append(
                f"foxglove: {view.url} (Foxglove: Open connection, Foxglove WebSocket)"
            )
        if ros2:
            from playcall.ros2.dds_bridge import DdsBridge

            bridge = DdsBridge(
                runner.fleet, runner.bus, runner.monitor, key=runner.key, log=runner.log
            ).start()
            views.started.append(bridge)
            views.lines.append(f"ros2: {bridge.describe()}")
    except BaseException:
        views.close()
        raise
    return views


__all__ = ["Views", "open_views"]
