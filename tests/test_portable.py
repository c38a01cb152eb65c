"""Portable floating point: gaitsynth switches NumPy's AVX-512 loops off before NumPy loads."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from gaitsynth import portable

PROBE = """
import ctypes, glob, json, math, os, sys, warnings

def _corename():
    # the kernels OpenBLAS runs, where NumPy's wheel bundles it (None elsewhere)
    import numpy
    libs = glob.glob(os.path.join(os.path.dirname(numpy.__file__), "..", "numpy.libs",
                                  "libscipy_openblas*"))
    for lib in libs:
        for name in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename",
                     "openblas_get_corename"):
            f = getattr(ctypes.CDLL(lib), name, None)
            if f is not None:
                f.restype = ctypes.c_char_p
                return f().decode()
    return None

with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    {first}
import numpy as np
from gaitsynth import portable
from numpy._core._multiarray_umath import __cpu_features__ as feats
x = np.linspace(-30.0, 5.0, 20000)
print(json.dumps({{
    "status": portable.STATUS,
    "env": os.environ.get("NPY_DISABLE_CPU_FEATURES"),
    "blas_status": portable.BLAS_STATUS,
    "blas_env": os.environ.get("OPENBLAS_CORETYPE"),
    "blas_core": _corename(),
    "exp_libm": bool(np.array_equal(np.exp(x), [math.exp(v) for v in x.tolist()])),
    "acos_libm": bool(np.array_equal(np.arccos(x / 30), [math.acos(v / 30) for v in x.tolist()])),
    "avx512_on": bool(feats.get("AVX512F")),
    "warned": any("differs from libm" in str(w.message) for w in caught),
}}))
"""


def _probe(first: str, **env: str) -> dict:
    ours = (portable.DISABLE_ENV, portable.NATIVE_ENV, portable.BLAS_ENV)
    clean = {k: v for k, v in os.environ.items() if k not in ours}
    code = PROBE.format(first=first)
    argv = [sys.executable, "-c", code]
    run = subprocess.run(argv, env={**clean, **env}, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


def _cpu_has_avx512() -> bool:
    return _probe("", GAITSYNTH_NATIVE_SIMD="1")["avx512_on"]


def test_targets_by_numpy_version() -> None:
    assert portable.avx512_targets("2.4.6") == ("X86_V4", "AVX512_ICL", "AVX512_SPR")
    assert portable.avx512_targets("3.0.0") == ("X86_V4", "AVX512_ICL", "AVX512_SPR")
    assert "AVX512_SKX" in portable.avx512_targets("1.26.4")
    assert "AVX512F" in portable.avx512_targets("2.3.1")
    with pytest.raises(ValueError, match="not a NumPy version"):
        portable.avx512_targets("two")


def test_imported_first_numpy_exp_is_libm() -> None:
    """Imported before NumPy, gaitsynth leaves NumPy's exp and arccos libm's on any CPU."""
    got = _probe("import gaitsynth")
    assert got["env"] == " ".join(portable.avx512_targets(__import__("numpy").__version__))
    assert got["status"].startswith("AVX-512 loops off")
    assert got["exp_libm"] and got["acos_libm"] and not got["warned"]


def test_user_settings_are_kept() -> None:
    """A user's own NPY_DISABLE_CPU_FEATURES stays; GAITSYNTH_NATIVE_SIMD=1 sets nothing."""
    got = _probe("import gaitsynth", NPY_DISABLE_CPU_FEATURES="AVX512_SPR")
    assert got["env"] == "AVX512_SPR" and got["status"].startswith("NPY_DISABLE_CPU_FEATURES")
    assert got["warned"] == (not got["exp_libm"])  # warned exactly where exp is not libm's
    got = _probe("import gaitsynth", GAITSYNTH_NATIVE_SIMD="1")
    assert got["env"] is None and got["status"].startswith("GAITSYNTH_NATIVE_SIMD")
    assert not got["warned"]  # the user asked for NumPy's own loops


@pytest.mark.skipif(not _cpu_has_avx512(), reason="the CPU has no AVX-512: nothing to switch off")
def test_avx512_cpu_numpy_first_warns() -> None:
    """On an AVX-512 CPU NumPy's own exp is not libm's; NumPy loaded first draws the warning."""
    assert not _probe("", GAITSYNTH_NATIVE_SIMD="1")["exp_libm"]
    got = _probe("import numpy; import gaitsynth")
    assert got["status"].startswith("NumPy loaded before gaitsynth") and got["env"] is None
    assert got["warned"] and not got["exp_libm"]


_AVX2 = {"avx2", "fma"} <= (portable.cpu_flags() or set())


@pytest.mark.skipif(not _AVX2, reason="no AVX2 and FMA seen (or not Linux): nothing is pinned")
def test_openblas_runs_its_haswell_kernels_and_user_settings_are_kept() -> None:
    """Imported first on an AVX2 CPU, gaitsynth pins OpenBLAS's kernels to Haswell's
    (what it runs, read from OpenBLAS where NumPy bundles it); a user's own choice and
    GAITSYNTH_NATIVE_SIMD=1 are left alone."""
    got = _probe("import gaitsynth")
    assert got["blas_env"] == "Haswell" and got["blas_status"].startswith("OpenBLAS kernels")
    assert got["blas_core"] in ("Haswell", None)
    got = _probe("import gaitsynth", OPENBLAS_CORETYPE="Sandybridge")
    assert got["blas_env"] == "Sandybridge" and got["blas_status"].startswith("OPENBLAS")
    got = _probe("import gaitsynth", GAITSYNTH_NATIVE_SIMD="1")
    assert got["blas_env"] is None and got["blas_status"].startswith("GAITSYNTH_NATIVE_SIMD")
    got = _probe("import numpy; import gaitsynth")
    assert got["blas_env"] is None and got["blas_status"].startswith("NumPy loaded before")


def test_openblas_choice_by_cpu_and_settings(tmp_path) -> None:
    """Haswell's kernels only where the CPU has AVX2 and FMA (elsewhere they would stop
    the process), and never over the user's choice or once NumPy has loaded."""
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nflags\t\t: fpu sse2 avx avx2 fma\n")
    flags = portable.cpu_flags(str(info))
    assert flags == {"fpu", "sse2", "avx", "avx2", "fma"}
    assert portable.cpu_flags(str(tmp_path / "none")) is None
    choice = portable.openblas_choice
    assert choice({}, False, flags)[0] == "Haswell"
    assert choice({}, False, {"sse2", "avx"})[0] is None  # no AVX2: not pinned
    assert choice({}, False, flags - {"fma"})[0] is None
    assert choice({}, False, None)[0] is None  # flags not readable (not Linux)
    assert choice({"OPENBLAS_CORETYPE": "Zen"}, False, flags) == (
        None, "OPENBLAS_CORETYPE set by the user: 'Zen'")  # fmt: skip
    assert choice({"GAITSYNTH_NATIVE_SIMD": "1"}, False, flags)[0] is None
    assert choice({"GAITSYNTH_NATIVE_SIMD": "0"}, False, flags)[0] == "Haswell"
    assert choice({}, True, flags)[0] is None  # OpenBLAS loaded with NumPy already
