"""The BDD backend: CUDD through the ``dd.cudd`` binding, chosen explicitly.

playcall's engine is written against CUDD (Somenzi's Colorado University Decision Diagram
package) as wrapped by ``dd.cudd``. There is no silent fallback to the pure-Python
``dd.autoref`` backend: it is two orders of magnitude slower, and speed is the point of
the engine. If ``dd.cudd`` cannot be imported, :func:`load_cudd` raises
:class:`playcall.errors.BackendError` telling how to install it.

``dd`` ships no type information for its Cython module, so BDD nodes are described here
by the small structural :class:`Node` protocol: the operators the engine uses on
``dd.cudd.Function`` objects. Managers are typed ``Any`` at the boundary and wrapped by
:class:`playcall.symbolic.context.SymbolicContext`, whose methods are typed.
"""

from __future__ import annotations

import warnings
from types import ModuleType
from typing import Any, Protocol

from playcall.errors import BackendError

__all__ = ["INSTALL_HINT", "Node", "load_cudd", "manager_statistics"]

INSTALL_HINT = (
    "playcall needs the CUDD binding of the `dd` package (module `dd.cudd`). "
    "The binary wheels of dd >= 0.6.0 on PyPI include it for Linux and macOS: "
    "`pip install 'dd>=0.6.0'`. Where no wheel exists, build it from source with CUDD: "
    "`DD_FETCH=1 DD_CUDD=1 pip install --force-reinstall --no-binary dd 'dd>=0.6.0'` "
    "(needs a C compiler and network access to download CUDD)."
)


class Node(Protocol):
    """A BDD node (a ``dd.cudd.Function``): the operations the engine relies on.

    Equality is identity of the canonical node, hence O(1); ``len(node)`` is the number
    of DAG nodes below it.
    """

    def __and__(self, other: Node, /) -> Node: ...

    def __or__(self, other: Node, /) -> Node: ...

    def __invert__(self) -> Node: ...

    def __eq__(self, other: object, /) -> bool: ...

    def __ne__(self, other: object, /) -> bool: ...

    def __hash__(self) -> int: ...

    def __len__(self) -> int: ...

    def implies(self, other: Node, /) -> Node: ...

    def equiv(self, other: Node, /) -> Node: ...


_CUDD: ModuleType | None = None


def load_cudd() -> ModuleType:
    """Return the ``dd.cudd`` module, or raise :class:`BackendError` with install help."""
    global _CUDD
    if _CUDD is not None:
        return _CUDD
    try:
        import dd.cudd as cudd
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise BackendError(f"cannot import dd.cudd ({exc}). {INSTALL_HINT}") from exc
    module: ModuleType = cudd
    _CUDD = module
    return module


def manager_statistics(bdd: Any) -> dict[str, Any]:
    """CUDD's statistics of a manager (``BDD.statistics``) without dd's UserWarning about
    the unit of ``mem`` (which pytest would turn into an error)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        stats: dict[str, Any] = bdd.statistics()
    return stats
