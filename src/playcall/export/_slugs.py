"""The layout both slugs formats share: ``[INPUT]``, ``[OUTPUT]`` and the six formula
sections, an invariant's initial copy after the owner's own initial conditions."""

from __future__ import annotations

from collections.abc import Sequence

from playcall.spec.model import Part

__all__ = ["ORDER", "SECTION", "SlugsLayout"]

SECTION: dict[Part, str] = {
    "env_init": "ENV_INIT",
    "sys_init": "SYS_INIT",
    "env_safety": "ENV_TRANS",
    "sys_safety": "SYS_TRANS",
    "env_liveness": "ENV_LIVENESS",
    "sys_liveness": "SYS_LIVENESS",
}
ORDER: tuple[Part, ...] = tuple(SECTION)


class SlugsLayout:
    """The lines of the six formula sections of one slugs file."""

    def __init__(self) -> None:
        self.lines: dict[Part, list[str]] = {part: [] for part in ORDER}
        self.late_init: dict[Part, list[str]] = {"env_init": [], "sys_init": []}

    @staticmethod
    def init_part(owner: str) -> Part:
        return "env_init" if owner == "env" else "sys_init"

    @staticmethod
    def trans_part(owner: str) -> Part:
        return "env_safety" if owner == "env" else "sys_safety"

    def text(self, head: Sequence[str], inputs: Sequence[str], outputs: Sequence[str]) -> str:
        """The file: ``head`` (the comment header, or nothing), the declarations, the
        sections (each owner's late initial lines after its own)."""
        out: list[str] = []
        if head:
            out.extend(head)
            out.append("")
        for title, declarations in (("INPUT", inputs), ("OUTPUT", outputs)):
            out.append(f"[{title}]")
            out.extend(declarations)
            out.append("")
        for part in ORDER:
            out.append(f"[{SECTION[part]}]")
            out.extend(self.lines[part])
            out.extend(self.late_init.get(part, ()))
            out.append("")
        return "\n".join(out).rstrip("\n") + "\n"
