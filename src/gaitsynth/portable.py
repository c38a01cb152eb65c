"""Portable floating point: the same bits on every x86-64 CPU, AVX-512 or not.

NumPy picks its loops for ``exp``, ``log``, ``arccos``, ``arctan2``, ``tanh``, ... by
the CPU when it loads. On a CPU with AVX-512 (NumPy's X86_V4) its float64 ``exp``
differs from the AVX2 / libm one in the last bit on about 5 % of arguments (measured
with NumPy 2.4: 92,409 of 2,000,000 on [-50, 5]; ``arccos`` 9 %, ``arctan2`` 8 %). One
last bit can flip a stance / swing decision and then a whole walk, so a seed's figures
would depend on the CPU that ran it. gaitsynth therefore asks NumPy for no AVX-512
dispatch (``NPY_DISABLE_CPU_FEATURES``) when it is imported before NumPy, as its
command line and its tests always are: every figure is then the one an AVX2 machine
gives (``exp``, ``log``, ``arccos`` and ``arctan2`` equal to libm's, bit for bit).

OpenBLAS (NumPy's linear algebra: CMA-ES's eigendecompositions in ``experiment
bound``) picks its kernels by the CPU too: its SkylakeX kernels on an AVX-512 CPU give
other last bits than its Haswell ones, and CMA-ES then searches elsewhere (measured:
``experiment bound``'s speed row 0.7455 against the documented 0.7665; with the Haswell
kernels the report byte for byte). So on a Linux CPU with AVX2 and FMA gaitsynth also
sets ``OPENBLAS_CORETYPE=Haswell`` (a user's own setting kept), before NumPy loads.

Set ``GAITSYNTH_NATIVE_SIMD=1`` to keep NumPy's and OpenBLAS's own choice. Where NumPy
loaded first (a notebook that imported it before gaitsynth) or the CPU is not x86-64,
nothing can be switched; :func:`check` then warns once if ``exp`` is not libm's.
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from importlib.metadata import PackageNotFoundError, version

#: NumPy's AVX-512 dispatch targets: grouped from NumPy 2.4, one by one before it.
_AVX512_GROUPED = ("X86_V4", "AVX512_ICL", "AVX512_SPR")
_AVX512_SINGLE = (
    "AVX512F", "AVX512CD", "AVX512_KNL", "AVX512_KNM", "AVX512_SKX", "AVX512_CLX",
    "AVX512_CNL", "AVX512_ICL", "AVX512_SPR",
)  # fmt: skip
NATIVE_ENV = "GAITSYNTH_NATIVE_SIMD"
DISABLE_ENV = "NPY_DISABLE_CPU_FEATURES"
BLAS_ENV = "OPENBLAS_CORETYPE"
#: OpenBLAS's kernels of AVX2 CPUs (Haswell and later, AMD Zen): the documented figures'
BLAS_CORE = "Haswell"


def avx512_targets(numpy_version: str) -> tuple[str, ...]:
    """NumPy's names for its AVX-512 dispatch targets in ``numpy_version`` ("2.4.6")."""
    try:
        major, minor = (int(p) for p in numpy_version.split(".")[:2])
    except ValueError:
        raise ValueError(f"not a NumPy version: {numpy_version!r}") from None
    return _AVX512_GROUPED if (major, minor) >= (2, 4) else _AVX512_SINGLE


def switch_off_avx512() -> str:
    """Ask NumPy, not yet loaded, for no AVX-512 loops; what was done, in words.

    Leaves a user's own ``NPY_DISABLE_CPU_FEATURES`` and ``GAITSYNTH_NATIVE_SIMD=1``
    alone. Sets ``os.environ``, so worker processes NumPy starts later inherit it.
    """
    if os.environ.get(NATIVE_ENV, "") not in ("", "0"):
        return f"{NATIVE_ENV} set: NumPy's own dispatch"
    if DISABLE_ENV in os.environ:
        return f"{DISABLE_ENV} set by the user: {os.environ[DISABLE_ENV]!r}"
    if "numpy" in sys.modules:
        return "NumPy loaded before gaitsynth: its dispatch stays as it is"
    try:
        targets = avx512_targets(version("numpy"))
    except PackageNotFoundError:  # pragma: no cover - numpy is a dependency
        return "NumPy not installed"
    os.environ[DISABLE_ENV] = " ".join(targets)
    return f"AVX-512 loops off: {DISABLE_ENV}={os.environ[DISABLE_ENV]!r}"


def cpu_flags(path: str = "/proc/cpuinfo") -> set[str] | None:
    """The CPU's feature flags (Linux's ``/proc/cpuinfo``); None where it cannot be read."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        return None
    return None


def openblas_choice(env: dict[str, str], numpy_loaded: bool,
                    flags: set[str] | None) -> tuple[str | None, str]:  # fmt: skip
    """The ``OPENBLAS_CORETYPE`` to set (None: none) and why, in words: Haswell's kernels
    where the CPU's ``flags`` have AVX2 and FMA (forced elsewhere they would stop the
    process on an illegal instruction), unless the user set ``OPENBLAS_CORETYPE`` or
    ``GAITSYNTH_NATIVE_SIMD=1`` in ``env``, or NumPy (and OpenBLAS) already loaded."""
    if env.get(NATIVE_ENV, "") not in ("", "0"):
        return None, f"{NATIVE_ENV} set: OpenBLAS's own kernels"
    if BLAS_ENV in env:
        return None, f"{BLAS_ENV} set by the user: {env[BLAS_ENV]!r}"
    if numpy_loaded:
        return None, "NumPy loaded before gaitsynth: OpenBLAS's kernels stay as they are"
    if flags is None or not {"avx2", "fma"} <= flags:
        return None, "no AVX2 and FMA seen: OpenBLAS's own kernels"
    return BLAS_CORE, f"OpenBLAS kernels pinned: {BLAS_ENV}={BLAS_CORE}"


def pin_openblas() -> str:
    """Set :func:`openblas_choice`'s ``OPENBLAS_CORETYPE`` in ``os.environ`` (worker
    processes inherit it); what was done, in words."""
    core, status = openblas_choice(dict(os.environ), "numpy" in sys.modules, cpu_flags())
    if core is not None:
        os.environ[BLAS_ENV] = core
    return status


def exp_is_libm() -> bool:
    """Whether NumPy's float64 ``exp`` equals libm's (``math.exp``) on 2,048 arguments."""
    import numpy as np

    x = np.linspace(-30.0, 5.0, 2048)
    return bool(np.array_equal(np.exp(x), [math.exp(v) for v in x.tolist()]))


def check() -> bool:
    """Warn once (RuntimeWarning) where NumPy's ``exp`` is not libm's; True where it is."""
    if exp_is_libm():
        return True
    warnings.warn(
        "NumPy's exp differs from libm's on this machine (NumPy loaded before gaitsynth, "
        f"or {DISABLE_ENV} leaves AVX-512 on): results may differ from the documented "
        f"figures. Import gaitsynth first, or see gaitsynth.portable.",
        RuntimeWarning,
        stacklevel=3,
    )
    return False


STATUS = switch_off_avx512()
BLAS_STATUS = pin_openblas()
