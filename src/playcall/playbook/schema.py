"""The JSON Schema (draft 2020-12) of the Playbook file format, for editors.

The schema is ``schema.json`` beside this module (the single source; tests check that
it accepts every playbook the loader accepts on a range of inputs). It describes the
shape of the file only; cross-references (that ``region_1`` names a declared region,
and so on) are checked by :func:`playcall.playbook.load_playbook`.
"""

from __future__ import annotations

import json
from importlib import resources
from typing import Any


def playbook_json_schema() -> dict[str, Any]:
    """A fresh copy of the JSON Schema of playbook files."""
    text = resources.files("playcall.playbook").joinpath("schema.json").read_text("utf-8")
    schema = json.loads(text)
    assert isinstance(schema, dict)
    return schema
