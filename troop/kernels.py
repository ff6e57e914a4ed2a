"""The same numpy and OpenBLAS kernels on every x86-64 CPU with AVX2 (OpenBLAS's on Linux), so
that a run's bits are meant not to depend on which of them it ran on.

numpy chooses its loops when it loads, by the CPU: on one with AVX-512 (numpy's X86_V4) its
float64 `exp` and `log` are its own vector code, which differs from the C library's in the last
bit for some inputs; on a CPU with AVX2 alone (X86_V3) they are the C library's.
A run is chaotic enough that one such bit changes its log: `two_groups seed=3` logged other
bytes on an AMD EPYC (AVX2) than on the AVX-512 machine its golden digest came from. OpenBLAS
likewise picks its kernels by the CPU (Haswell's on AVX2, SkylakeX's on AVX-512).

So before numpy loads (`troop/__init__.py` calls `pin` first), numpy's X86_V4 loops are turned
off (`NPY_DISABLE_CPU_FEATURES`) and, on a CPU with AVX2 and FMA (read from Linux's
/proc/cpuinfo: elsewhere OpenBLAS keeps its own choice), OpenBLAS is held to its Haswell kernels
(`OPENBLAS_CORETYPE`): such a CPU then runs what an AVX2 machine runs. A value the user set is
kept (an empty one lets numpy use AVX-512 again: faster exponentials, other bits). The target
names are numpy 2.4's (pyproject's floor); a numpy that does not dispatch them warns
(ImportWarning). Standard library only: this runs before anything else of troop.
"""

from __future__ import annotations

import os
import platform
import sys
import warnings
from pathlib import Path
from typing import Any

NUMPY_FEATURES = "NPY_DISABLE_CPU_FEATURES"
AVX512_TARGETS = "X86_V4 AVX512_ICL AVX512_SPR"  # numpy >= 2.4's dispatch targets above AVX2
BLAS_CORE = "OPENBLAS_CORETYPE"
BLAS_KERNELS = "Haswell"  # what OpenBLAS runs on a CPU with AVX2 and FMA but no AVX-512
CPU_FLAGS = Path("/proc/cpuinfo")
X86_64 = {"x86_64", "amd64"}  # platform.machine(), lowered: Linux's and macOS's; Windows's
LATE = (
    "numpy was imported before troop and runs its AVX-512 loops: this process's runs may differ "
    "in the last bits from other machines' (import troop first, see troop.kernels)"
)


def pin() -> None:
    """Set both variables (unless set) for numpy and OpenBLAS to read when they load. If numpy is
    loaded already, what it chose stays: a RuntimeWarning when that is its AVX-512 loops and the
    user did not ask for them."""
    numpy = sys.modules.get("numpy")
    if numpy is None:
        for name, value in pins(platform.machine(), cpu_flags()).items():
            os.environ.setdefault(name, value)
    elif avx512_loops(numpy) and NUMPY_FEATURES not in os.environ:
        warnings.warn(LATE, RuntimeWarning, stacklevel=2)


def avx512_loops(numpy: Any) -> bool:
    """Whether a loaded numpy runs its X86_V4 loops (read off the module, nothing imported)."""
    umath = getattr(getattr(numpy, "_core", None), "_multiarray_umath", None)
    return bool(getattr(umath, "__cpu_features__", {}).get("X86_V4"))


def pins(machine: str, flags: set[str]) -> dict[str, str]:
    """The variables to set on a CPU of this architecture (`platform.machine()`) and these
    feature flags (Linux's names): none off x86-64, where numpy has no X86_V4 to turn off."""
    if machine.lower() not in X86_64:
        return {}
    if {"avx2", "fma"} <= flags:
        return {NUMPY_FEATURES: AVX512_TARGETS, BLAS_CORE: BLAS_KERNELS}
    return {NUMPY_FEATURES: AVX512_TARGETS}


def cpu_flags() -> set[str]:
    """The CPU's feature flags as Linux lists them, from the first processor's entry (read up to
    there only: every `import troop` runs this); empty elsewhere, or if unreadable."""
    try:
        with CPU_FLAGS.open() as listing:
            for line in listing:
                name, _, flags = line.partition(":")
                if name.strip() == "flags":
                    return set(flags.split())
    except OSError:
        pass
    return set()
