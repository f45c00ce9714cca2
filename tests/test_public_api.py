"""Every name the package exports resolves, and the quick-start in its docstring runs."""

from __future__ import annotations

import playcall

from .conftest import ISR


def test_every_exported_name_resolves() -> None:
    for name in playcall.__all__:
        assert getattr(playcall, name) is not None, name


def test_quick_start() -> None:
    playbook = playcall.load_playbook(ISR)
    spec = playcall.compile_playbook(playbook)
    result = playcall.synthesize(spec)
    assert result.realizable and result.verification is not None and result.verification.ok
    executor = playcall.make_executor(result.controller)
    executor.reset()
    inputs = {v.name: 0 for v in spec.variables if v.owner == "env"}
    inputs.update(TrackTargetBC=1, Fuel=1, Sensor=1)
    executor.step(inputs)
    assert executor.view().region == "R_BC"
