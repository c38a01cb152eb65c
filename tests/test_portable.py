"""Portable floating point: gaitsynth switches NumPy's AVX-512 loops off before NumPy loads."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from gaitsynth import portable

PROBE = """
import json, math, os, sys, warnings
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
    "exp_libm": bool(np.array_equal(np.exp(x), [math.exp(v) for v in x.tolist()])),
    "acos_libm": bool(np.array_equal(np.arccos(x / 30), [math.acos(v / 30) for v in x.tolist()])),
    "avx512_on": bool(feats.get("AVX512F")),
    "warned": any("differs from libm" in str(w.message) for w in caught),
}}))
"""


def _probe(first: str, **env: str) -> dict:
    ours = (portable.DISABLE_ENV, portable.NATIVE_ENV)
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
