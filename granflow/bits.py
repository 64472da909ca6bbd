"""What the bits of a run depend on besides its scene and seed: numpy's version, the
processor's architecture and the SIMD code paths numpy dispatches to on it.

numpy picks its compiled loops by CPU (AVX2, AVX-512, NEON, ...) and they may round the same
operation differently in the last bit; a chaotic flow turns that into a different run. So a
run is reproducible bit for bit on one platform, as this module names it, and only in its
statistics across platforms. ``NPY_DISABLE_CPU_FEATURES`` switches paths off, which gives
another platform on the same machine.

>>> platform_key().startswith("numpy ")
True
"""

from __future__ import annotations

import importlib
import platform

import numpy as np


def simd_level() -> str:
    """The SIMD targets numpy dispatches to here, joined by ``+`` (``X86_V3``), or its
    baseline when every dispatch target is unavailable or switched off."""
    try:  # a private module, without stubs: its three attributes are read as they are
        umath = importlib.import_module("numpy._core._multiarray_umath")
    except ImportError:  # numpy 1.x
        umath = importlib.import_module("numpy.core._multiarray_umath")
    enabled = [t for t in umath.__cpu_dispatch__ if umath.__cpu_features__.get(t)]
    return "+".join(enabled) or "baseline " + "+".join(umath.__cpu_baseline__)


def platform_key() -> str:
    """The platform a run's bits belong to: ``numpy 2.4.6, x86_64, X86_V3``."""
    return f"numpy {np.__version__}, {platform.machine()}, {simd_level()}"
