"""Golden-file tests of every exporter on the ISR playbook (and of the ``.aut`` writer on a
small controller).

The expected texts are in ``tests/golden/export/``. After an intended change of an
exporter, regenerate them with::

    PLAYCALL_UPDATE_GOLDEN=1 .venv/bin/python -m pytest tests/test_export_golden.py

and review the diff before committing.
"""

from __future__ import annotations

import dataclasses
import functools
import os
from pathlib import Path

import pytest

import playcall
from playcall.export import FORMATS, SUFFIXES, export_spec
from playcall.export.aut import to_aut
from playcall.export.tlsf import to_tlsf
from playcall.pipeline import LoadedSpec, load_spec, synthesize
from playcall.playbook import parse_playbook
from playcall.spec.compiler import compile_playbook

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "golden" / "export"
UPDATE = os.environ.get("PLAYCALL_UPDATE_GOLDEN") == "1"
ISR_SOURCE = "examples/isr/playbook.yaml"

SMALL_PLAYBOOK = """\
playbook: patrol
vehicles: [v1]
hub: Base
regions: {Base: {}, Field: {}}
adjacency: star
behaviors:
  Survey: {task: AreaSearchTask}
sensors:
  Ok: {kind: health}
plays:
  SurveyField: {behavior_1: Survey, region_1: Field, health: [Ok]}
"""


@functools.cache
def isr() -> LoadedSpec:
    loaded = load_spec(ROOT / ISR_SOURCE)
    # the header names the source: keep it independent of where the checkout is
    spec = dataclasses.replace(loaded.spec, source=ISR_SOURCE)
    return LoadedSpec(spec, loaded.playbook, loaded.path)


def check_golden(name: str, text: str) -> None:
    path = GOLDEN / name
    if UPDATE:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        return
    assert path.exists(), f"missing golden file {path}; run with PLAYCALL_UPDATE_GOLDEN=1"
    expected = path.read_text(encoding="utf-8")
    assert text == expected, (
        f"{name} differs from its golden file; if the change is intended, regenerate with "
        "PLAYCALL_UPDATE_GOLDEN=1 and review the diff"
    )


@pytest.mark.parametrize("fmt", FORMATS)
def test_isr_golden(fmt: str) -> None:
    loaded = isr()
    text = export_spec(loaded.spec, fmt, playbook=loaded.playbook)
    check_golden(f"isr{SUFFIXES[fmt]}", text)


def test_isr_tlsf_strict_golden() -> None:
    check_golden("isr-strict.tlsf", to_tlsf(isr().spec, strict=True))


def test_small_controller_aut_golden() -> None:
    playbook = parse_playbook(SMALL_PLAYBOOK, "patrol.yaml")
    result = synthesize(compile_playbook(playbook), explicit=True)
    assert result.explicit is not None
    check_golden("patrol.aut", to_aut(result.explicit))


@pytest.mark.parametrize("fmt", FORMATS)
def test_every_file_starts_with_the_header(fmt: str) -> None:
    loaded = isr()
    first = export_spec(loaded.spec, fmt, playbook=loaded.playbook).splitlines()[:2]
    assert f"playcall {playcall.__version__}" in first[0]
    assert "isr-demo" in first[1] and ISR_SOURCE in first[1]


def test_export_spec_rejects_unknown_formats() -> None:
    with pytest.raises(ValueError, match="unknown export format"):
        export_spec(isr().spec, "smv")
    assert FORMATS == ("structuredslugs", "slugsin", "spectra", "tlsf", "ltlmop")
