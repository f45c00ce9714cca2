"""slugs, the reference GR(1) synthesizer, as a live oracle: playcall's verdict equals
slugs' on every plain-GR(1) file of slugs' examples and on random specs, under both
initial-state semantics.

slugs is a yardstick, never a dependency: it is built on demand into the ignored
``.slugs/`` folder (``.ci/run`` builds it; by hand: ``sh build-slugs.sh .slugs`` from the
workplace's reference tools). Without the binary these tests are skipped, saying so.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from playcall.errors import InputError
from playcall.export import export_spec
from playcall.pipeline import load_spec
from playcall.synthesis import solve

from .conftest import ROOT
from .support.randspec import random_spec

if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.commands import (
    compile_structuredslugs,
    corpus_files,
    corpus_reason,
    slugs_verdict,
)

SLUGS = ROOT / ".slugs" / "slugs" / "src" / "slugs"
TREE = ROOT / ".slugs" / "slugs"
RANDOM_SPECS = 500

pytestmark = pytest.mark.skipif(
    not SLUGS.exists(),
    reason=f"slugs is not built ({SLUGS.relative_to(ROOT)} missing; .ci/run builds it)",
)

SEMANTICS = {"slugs": [], "robotics": ["--sysInitRoboticsSemantics"]}


def slugs_says(path: Path, semantics: str) -> bool:
    done = subprocess.run(
        [str(SLUGS), *SEMANTICS[semantics], str(path)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    verdict = slugs_verdict(done.stderr)
    assert verdict is not None, f"slugs gave no verdict on {path}: {done.stderr[-300:]}"
    return verdict


def _corpus() -> list[Path]:
    examples = TREE / "examples"
    return corpus_files(examples) if examples.is_dir() else []


@pytest.mark.parametrize(
    "path", _corpus(), ids=lambda p: p.relative_to(TREE / "examples").as_posix()
)
def test_every_example_gets_slugs_verdict(path: Path, tmp_path: Path) -> None:
    reason = corpus_reason(path)
    if reason is not None:
        pytest.skip(reason)
    if path.name == "basicEvasion.structuredslugs":
        pytest.skip("slugs needs more than 6 minutes on it (playcall: about 17 s)")
    readable = path
    if path.suffix == ".txt":  # slugsin text
        readable = tmp_path / f"{path.stem}.slugsin"
        readable.write_text(path.read_text())
    elif path.suffix == ".structureslugs":
        readable = tmp_path / f"{path.stem}.structuredslugs"
        readable.write_text(path.read_text())
    slugsin = readable
    if readable.suffix == ".structuredslugs":
        slugsin = tmp_path / f"{path.stem}.slugsin"
        failure = compile_structuredslugs(
            TREE / "tools" / "StructuredSlugsParser" / "compiler.py", readable, slugsin
        )
        assert failure is None, failure
    try:
        spec = load_spec(readable).spec
    except InputError as error:
        if "fastslow_ICRA" in path.name:
            pytest.xfail(
                "an environment liveness formula over a next output, which playcall "
                f"refuses and slugs accepts: {error.diagnostics[0].message}"
            )
        raise
    for semantics in SEMANTICS:
        ours = solve(spec, semantics=semantics).realizable  # type: ignore[arg-type]
        assert ours == slugs_says(slugsin, semantics), (path.name, semantics)


def test_random_specs_get_slugs_verdict(tmp_path: Path) -> None:
    agree = {"slugs": [0, 0], "robotics": [0, 0]}  # [realizable, unrealizable]
    inexpressible = 0
    for seed in range(RANDOM_SPECS):
        spec = random_spec(seed + 5000, liveness_next=seed % 5 == 0)
        file = tmp_path / f"r{seed}.slugsin"
        try:
            file.write_text(export_spec(spec, "slugsin"))
        except InputError:  # e.g. an assumption's liveness over next outputs
            inexpressible += 1
            continue
        for semantics in SEMANTICS:
            ours = solve(spec, semantics=semantics).realizable  # type: ignore[arg-type]
            assert ours == slugs_says(file, semantics), (seed, semantics)
            agree[semantics][0 if ours else 1] += 1
    # nearly all specs reach slugs, and both verdicts occur often enough to mean something
    assert inexpressible < RANDOM_SPECS // 10, inexpressible
    for counts in agree.values():
        assert min(counts) > RANDOM_SPECS // 10, agree
