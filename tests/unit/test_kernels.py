"""troop.kernels: numpy's AVX-512 loops off and OpenBLAS held to its Haswell kernels before numpy
loads, so a run takes the same bits on every x86-64 CPU with AVX2."""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys
import types
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

from troop import kernels

FIRST = (  # numpy unloaded after `import troop`, and both variables' values
    "import json, os, sys, troop; "
    "print(json.dumps([sys.modules.get('numpy') is None, {k: os.environ.get(k) for k in %r}]))"
)


def fresh_python(code: str, **env: str) -> str:
    """stdout of `python -c code` with both variables unset, then `env` set."""
    unset = {kernels.NUMPY_FEATURES, kernels.BLAS_CORE}
    base = {k: v for k, v in os.environ.items() if k not in unset}
    done = subprocess.run(
        [sys.executable, "-c", code], env={**base, **env}, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_numpy_here_runs_no_avx512_loop() -> None:
    # tests/conftest.py imports troop before numpy, as `python -m troop.run` does
    assert not __cpu_features__["X86_V4"]


def test_numpy_exp_and_log_are_the_c_librarys() -> None:
    # the property the pin buys: on an AVX-512 CPU numpy's own loops differ from these
    x = np.random.default_rng(0).uniform(-700.0, 2.0, 20_000)
    assert np.exp(x).tobytes() == np.array([math.exp(v) for v in x]).tobytes()
    y = np.exp(x)
    assert np.log(y).tobytes() == np.array([math.log(v) for v in y]).tobytes()


def test_importing_troop_sets_both_before_numpy_loads() -> None:
    names = [kernels.NUMPY_FEATURES, kernels.BLAS_CORE]
    unloaded, values = json.loads(fresh_python(FIRST % names))
    assert unloaded
    pinned = kernels.pins(platform.machine(), kernels.cpu_flags())
    assert values == {**dict.fromkeys(names), **pinned}
    if platform.machine().lower() in kernels.X86_64:
        assert values[kernels.NUMPY_FEATURES] == "X86_V4 AVX512_ICL AVX512_SPR"


def test_a_value_the_user_set_is_kept() -> None:
    names = [kernels.NUMPY_FEATURES, kernels.BLAS_CORE]
    given = {kernels.NUMPY_FEATURES: "", kernels.BLAS_CORE: "Zen"}
    _, values = json.loads(fresh_python(FIRST % names, **given))
    assert values == given


def test_nothing_is_set_once_numpy_is_loaded(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(kernels.NUMPY_FEATURES, raising=False)
    kernels.pin()  # numpy is loaded in this process: too late to choose its loops
    assert kernels.NUMPY_FEATURES not in os.environ


def test_pins_only_where_the_kernels_exist() -> None:
    assert kernels.pins("x86_64", {"avx2", "fma", "avx512f"}) == {
        kernels.NUMPY_FEATURES: kernels.AVX512_TARGETS,
        kernels.BLAS_CORE: "Haswell",
    }
    assert kernels.pins("AMD64", {"avx2"}) == {kernels.NUMPY_FEATURES: kernels.AVX512_TARGETS}
    assert kernels.pins("x86_64", set()) == {kernels.NUMPY_FEATURES: kernels.AVX512_TARGETS}
    assert kernels.pins("aarch64", {"avx2", "fma"}) == {}  # numpy would warn of X86_V4 there


def test_cpu_flags_read_from_linuxs_list(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    listing = tmp_path / "cpuinfo"
    listing.write_text("processor\t: 0\nmodel name\t: X\nflags\t\t: fpu avx2 fma\n\nflags : b\n")
    monkeypatch.setattr(kernels, "CPU_FLAGS", listing)
    assert kernels.cpu_flags() == {"fpu", "avx2", "fma"}
    monkeypatch.setattr(kernels, "CPU_FLAGS", tmp_path / "missing")
    assert kernels.cpu_flags() == set()


@pytest.mark.parametrize("entry", ["troop.app.cli", "pipelines.metrics", "pipelines.aggregate"])
def test_the_commands_pin_before_numpy_loads(entry: str) -> None:
    # pin() sets nothing once numpy is loaded: set means troop.kernels came first
    code = f"import os, {entry}; print(os.environ.get({kernels.NUMPY_FEATURES!r}))"
    expected = kernels.pins(platform.machine(), set()).get(kernels.NUMPY_FEATURES)
    assert fresh_python(code).strip() == str(expected)


def test_the_names_are_numpys_targets_above_avx2() -> None:
    # a name numpy does not dispatch would be ignored (and warned of): every target above
    # X86_V3 must be turned off, and nothing else
    if platform.machine().lower() not in kernels.X86_64:
        pytest.skip("numpy has no X86 targets here")
    assert set(__cpu_dispatch__) - {"X86_V3"} == set(kernels.AVX512_TARGETS.split())
    fresh_python("import troop, numpy", PYTHONWARNINGS="error::ImportWarning")


def test_a_numpy_loaded_first_with_avx512_loops_is_warned_of(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def loaded(x86_v4: bool) -> object:
        features = {"X86_V4": x86_v4}
        umath = types.SimpleNamespace(__cpu_features__=features)
        return types.SimpleNamespace(_core=types.SimpleNamespace(_multiarray_umath=umath))

    monkeypatch.delenv(kernels.NUMPY_FEATURES, raising=False)
    monkeypatch.setitem(sys.modules, "numpy", loaded(True))
    with pytest.warns(RuntimeWarning, match="imported before troop"):
        kernels.pin()
    monkeypatch.setitem(sys.modules, "numpy", loaded(False))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        kernels.pin()  # its AVX2 loops: nothing to say
        monkeypatch.setitem(sys.modules, "numpy", loaded(True))
        monkeypatch.setenv(kernels.NUMPY_FEATURES, "")
        kernels.pin()  # the user asked for AVX-512
