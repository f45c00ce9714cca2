"""A content-addressed cache of synthesized controllers.

The key of a controller is the SHA-256 of what determines it: the compiled specification
(with its provenance), the realizability semantics, the vehicles it is for, the playcall
version and the controller format version. A file ``<key>.json`` (a version 2 controller
file) under the cache directory is reused by every command that would synthesize the same
controller again: vehicles of one playbook share one synthesis, and ``playcall simulate
PLAYBOOK`` does not synthesize again while the playbook is unchanged.

The directory is ``$PLAYCALL_CACHE_DIR``, else ``$XDG_CACHE_HOME/playcall/controllers``,
else ``~/.cache/playcall/controllers``. ``PLAYCALL_CACHE=off`` disables the cache. Files
are written atomically; an unreadable or stale file is ignored and replaced.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from playcall.errors import PlaycallError
from playcall.spec.model import GR1Spec

__all__ = ["cache_dir", "cache_enabled", "cache_key", "cached_path", "load_cached", "store"]


def cache_enabled() -> bool:
    return os.environ.get("PLAYCALL_CACHE", "").lower() not in ("off", "0", "no", "false")


def cache_dir() -> Path:
    explicit = os.environ.get("PLAYCALL_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME")
    root = Path(base) if base else Path.home() / ".cache"
    return root / "playcall" / "controllers"


def cache_key(spec: GR1Spec, semantics: str, vehicles: tuple[str, ...]) -> str:
    from playcall import __version__
    from playcall.controller.jsonio import CONTROLLER_VERSION
    from playcall.spec.render import spec_to_json

    material = {
        "spec": spec_to_json(spec),
        "semantics": semantics,
        "vehicles": list(vehicles),
        "playcall": __version__,
        "format": CONTROLLER_VERSION,
    }
    text = json.dumps(material, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def cached_path(key: str) -> Path:
    return cache_dir() / f"{key}.json"


def load_cached(key: str) -> object | None:
    """The cached controller for ``key`` (a :class:`SymbolicController`), or ``None``."""
    if not cache_enabled():
        return None
    path = cached_path(key)
    if not path.is_file():
        return None
    from playcall.controller.jsonio import load_controller
    from playcall.controller.symbolic import SymbolicController

    try:
        controller = load_controller(path)
    except PlaycallError:
        return None
    return controller if isinstance(controller, SymbolicController) else None


def store(key: str, controller: object) -> Path | None:
    """Write ``controller`` under ``key``; ``None`` when the cache is off or the directory
    cannot be written (the cache is an optimisation, never a failure)."""
    if not cache_enabled():
        return None
    from playcall.controller.jsonio import save_controller
    from playcall.controller.symbolic import SymbolicController

    assert isinstance(controller, SymbolicController)
    try:
        return save_controller(controller, cached_path(key))
    except OSError:
        return None
