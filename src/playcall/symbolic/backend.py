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

import ctypes
import sys
import warnings
from types import ModuleType
from typing import Any, Literal, Protocol, TypeAlias

from playcall.errors import BackendError

__all__ = [
    "INSTALL_HINT",
    "Aggregation",
    "Node",
    "aggregation_of",
    "load_cudd",
    "manager_statistics",
    "new_manager",
    "set_aggregation",
]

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
    # dd imports networkx when it is installed, for graph exports playcall never uses;
    # that costs a tenth of a second at every start. Hide it while dd loads (only if
    # nothing imported networkx yet; dd then reports its graph features unavailable).
    hidden = "networkx" not in sys.modules
    if hidden:
        sys.modules["networkx"] = None  # type: ignore[assignment]
    try:
        import dd.cudd as cudd
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise BackendError(f"cannot import dd.cudd ({exc}). {INSTALL_HINT}") from exc
    finally:
        if hidden and sys.modules.get("networkx", 0) is None:
            del sys.modules["networkx"]
    module: ModuleType = cudd
    _CUDD = module
    return module


# Managers are kept alive here until nothing else refers to them. dd.cudd frees a manager
# with ``Cudd_Quit`` in ``BDD.__dealloc__`` and fails if nodes are still referenced; when a
# manager and its nodes end up in a reference cycle (an exception traceback holding a frame
# with a context is enough), the cyclic garbage collector may clear the nodes' reference to
# the manager first and free the manager before the nodes. Holding every manager here
# means the collector only ever frees nodes; a manager is dropped (and freed normally) once
# this registry holds the only reference, checked whenever a new manager is made.
_MANAGERS: list[Any] = []


def _release_unused() -> None:
    keep = [m for m in _MANAGERS if sys.getrefcount(m) > 3]  # list + loop variable + arg
    _MANAGERS[:] = keep


def new_manager(memory_bytes: int | None = None, cache_slots: int | None = None) -> Any:
    """A new ``dd.cudd.BDD`` manager, registered so that it outlives its nodes."""
    cudd = load_cudd()
    _release_unused()
    kwargs: dict[str, int] = {}
    if memory_bytes is not None:
        kwargs["memory_estimate"] = memory_bytes
    if cache_slots is not None:
        kwargs["initial_cache_size"] = cache_slots
    bdd = cudd.BDD(**kwargs)
    _MANAGERS.append(bdd)
    return bdd


def union(false: Any, items: Any) -> Any:
    """The disjunction of the BDDs ``items`` (``false``: the manager's false), pairwise: a
    balanced tree of disjunctions keeps the operands of each step alike in size, which is
    cheaper than a chain when there are many."""
    layer = [u for u in items if u != false]
    if not layer:
        return false
    while len(layer) > 1:
        nxt = [layer[k] | layer[k + 1] for k in range(0, len(layer) - 1, 2)]
        if len(layer) % 2:
            nxt.append(layer[-1])
        layer = nxt
    return layer[0]


def manager_statistics(bdd: Any) -> dict[str, Any]:
    """CUDD's statistics of a manager (``BDD.statistics``) without dd's UserWarning about
    the unit of ``mem`` (which pytest would turn into an error)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        stats: dict[str, Any] = bdd.statistics()
    return stats


# --- CUDD's aggregation during group sifting --------------------------------------------

Aggregation: TypeAlias = Literal["none", "symmetry"]
"""Whether CUDD's group sifting may fuse variables into new groups while it sifts.

* ``"none"`` (``CUDD_NO_CHECK``): sifting moves only the groups the context made (a bit
  and its primed copy) and places each variable inside its group where the BDDs are
  smallest. This is how slugs reorders (plain sifting over the same pairs).
* ``"symmetry"`` (``CUDD_GROUP_CHECK7``, CUDD's default): while it sifts, CUDD also fuses
  a variable with a neighbour that it finds (extended-)symmetric to it, or that the second
  difference of the level sizes says it interacts with, and moves them together.

``dd.cudd`` 0.6 has no call for this manager parameter, so :func:`set_aggregation` calls
``Cudd_SetGroupcheck`` of the CUDD that ``dd.cudd`` carries, through :mod:`ctypes`.
"""

_GROUPCHECK: dict[Aggregation, int] = {"none": 0, "symmetry": 7}  # Cudd_AggregationType
_NATIVE: Any = None


def _native() -> Any:
    """The CUDD library inside ``dd.cudd``'s extension module (its ``Cudd_*`` symbols are
    exported), with the prototypes used here."""
    global _NATIVE
    if _NATIVE is None:
        lib = ctypes.CDLL(load_cudd().__file__)
        lib.Cudd_SetGroupcheck.argtypes = [ctypes.c_void_p, ctypes.c_int]
        lib.Cudd_SetGroupcheck.restype = None
        lib.Cudd_ReadGroupcheck.argtypes = [ctypes.c_void_p]
        lib.Cudd_ReadGroupcheck.restype = ctypes.c_int
        lib.Cudd_ReadSize.argtypes = [ctypes.c_void_p]
        lib.Cudd_ReadSize.restype = ctypes.c_int
        _NATIVE = lib
    return _NATIVE


def _manager_address(bdd: Any) -> int:
    """The ``DdManager *`` of a ``dd.cudd.BDD``, read from the object's C layout.

    Cython lays out ``cdef class BDD`` as the object header (reference count, type), the
    virtual-method table, then ``DdManager *manager`` and ``object vars``. The layout is
    checked, not assumed: the word after the manager must be the address of ``bdd.vars``,
    and CUDD must report as many variables as ``bdd.vars`` holds. Raises
    :class:`BackendError` if either check fails (a ``dd`` whose layout differs)."""
    word = ctypes.sizeof(ctypes.c_void_p)
    base = id(bdd)
    manager = ctypes.c_void_p.from_address(base + 3 * word).value
    vars_address = ctypes.c_void_p.from_address(base + 4 * word).value
    if not manager or vars_address != id(bdd.vars):
        raise BackendError(
            "this version of dd.cudd lays out its BDD manager differently from dd 0.6, so "
            "playcall cannot set CUDD's aggregation; use ContextOptions(aggregation=None) "
            f"or install dd 0.6. {INSTALL_HINT}"
        )
    if _native().Cudd_ReadSize(manager) != len(bdd.vars):
        raise BackendError(
            "dd.cudd's BDD manager does not match the CUDD found in its module; use "
            f"ContextOptions(aggregation=None). {INSTALL_HINT}"
        )
    return int(manager)


def set_aggregation(bdd: Any, aggregation: Aggregation) -> None:
    """Set how CUDD's group sifting aggregates variables in the manager ``bdd`` (see
    :data:`Aggregation`)."""
    _native().Cudd_SetGroupcheck(_manager_address(bdd), _GROUPCHECK[aggregation])


def aggregation_of(bdd: Any) -> Aggregation | None:
    """The manager's aggregation setting, or ``None`` for one of CUDD's other settings."""
    value = _native().Cudd_ReadGroupcheck(_manager_address(bdd))
    for name, code in _GROUPCHECK.items():
        if code == value:
            return name
    return None
