"""playcall for robotics engineers: ROS 2 message types, mission logs as MCAP and
rosbag2, a Foxglove live view, and the fleet on ROS 2 topics over DDS (docs/ros2.md).

Everything here needs the optional packages of ``pip install 'playcall[ros2]'``
(cyclonedds, cyclonedds-idl, rosbags, mcap, mcap-ros2-support, foxglove-sdk); none needs
a ROS installation. :func:`require` turns a missing one into :class:`Ros2Unavailable`,
which the CLI reports with the install hint (exit code 2). This module imports none of
them.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from playcall.errors import PlaycallError

INSTALL_HINT = "pip install 'playcall[ros2]'"


class Ros2Unavailable(PlaycallError):
    """An optional package of the ``ros2`` extra is not installed."""


def require(module: str, package: str, feature: str) -> ModuleType:
    """Import ``module`` (of the PyPI ``package``), or raise :class:`Ros2Unavailable`
    saying that ``feature`` needs it and how to install it."""
    try:
        return importlib.import_module(module)
    except ImportError as error:
        raise Ros2Unavailable(
            f"{feature} needs the Python package {package}, which is not installed "
            f"({error}); install it with: {INSTALL_HINT}"
        ) from None


__all__ = ["INSTALL_HINT", "Ros2Unavailable", "require"]
