"""Graphviz DOT of a controller, states labelled in playbook terms.

Rendered to SVG/PNG with the ``dot`` program when Graphviz is installed
(:func:`render_dot`); the DOT text itself needs nothing.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from playcall.controller.model import Controller


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def state_label(controller: Controller, state: int) -> str:
    view = controller.view(state)
    lines = [f"#{state}  goal {controller.states[state].goal}"]
    if view.region is not None:
        lines.append(view.region)
    lines.append(", ".join(view.behaviors) or "(no behavior)")
    lines.append(f"play: {view.play or '-'}")
    on = [name for name, value in view.sensors if value]
    lines.append("sensors: " + (", ".join(on) or "-"))
    lines.extend(f"{name}={value}" for name, value in view.other)
    return "\\n".join(lines)


def to_dot(controller: Controller) -> str:
    out = [
        f"digraph {_quote(controller.name or 'controller')} {{",
        "  rankdir=LR;",
        '  node [shape=box, style="rounded,filled", fillcolor="#eef3fb", fontname="Helvetica",'
        " fontsize=10];",
        '  edge [color="#667788", arrowsize=0.6];',
        '  start [shape=point, width=0.15, fillcolor="black"];',
    ]
    for state in controller.states:
        out.append(f"  s{state.id} [label={_quote(state_label(controller, state.id))}];")
    for first in controller.initial:
        out.append(f"  start -> s{first};")
    for source, successors in enumerate(controller.successors):
        for target in sorted(set(successors)):
            out.append(f"  s{source} -> s{target};")
    out.append("}")
    return "\n".join(out) + "\n"


def render_dot(dot_text: str, path: Path, fmt: str = "svg") -> Path | None:
    """Render with Graphviz; returns the file, or None when ``dot`` is not installed."""
    program = shutil.which("dot")
    if program is None:
        return None
    target = path.with_suffix(f".{fmt}")
    tmp = target.with_name(f".{target.name}.tmp")
    subprocess.run(
        [program, f"-T{fmt}", "-o", str(tmp)], input=dot_text.encode(), check=True, timeout=120
    )
    tmp.replace(target)
    return target
