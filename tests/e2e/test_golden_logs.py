"""Golden logs: today's scenarios keep their bytes while new options are off. The digests are
those of the first logs of this format (kept identical through every change since), but for
two_groups seed=3's: its first digest, 5f9c203c...dbdaf, was a CPU with AVX-512's, whose numpy
exponentials differ in the last bit; `troop.kernels` is meant to make every x86-64 CPU with
AVX2 log the bytes an AVX2 machine (an AMD EPYC here) logs (not checked on an AVX-512 one)."""

from __future__ import annotations

import hashlib

import pytest
from support.cli import Cli, assert_ok

from troop.log_contract import LOG_FILE

GOLDEN = {
    "two_groups seed=3": (
        ("scenario=two_groups", "seed=3"),
        "ab32381a3d755acb9fb757e88031820e871eeb2571211d053213bf4a35793109",
    ),
    "passino deterministic": (
        ("scenario=passino", "planner.perturbation.enabled=false"),
        "4f0fb4c7361ffa260ac4bd12efcf28df650460eb80ebb55f43d34fc5ed0a72da",
    ),
}


@pytest.mark.parametrize("name", GOLDEN)
def test_the_golden_runs_keep_their_bytes(cli: Cli, name: str) -> None:
    overrides, sha256 = GOLDEN[name]
    assert_ok(cli(*overrides))
    assert hashlib.sha256((cli.run_dir / LOG_FILE).read_bytes()).hexdigest() == sha256
