"""Keep numba's on-disk cache of the reference kernels consistent with their sources.

numba keys a cached function on its own file only; kernels here inline functions from sibling files
(``gear.py``, ``contact.py``, ``neighbors.py``), so a change there would leave a stale compiled ``_advance``.
Before the kernels are imported, a hash of all kernel sources is compared with the one stored next to the
cache, and the cache files of this package are removed when they differ.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
from pathlib import Path

SOURCES = ("contact.py", "gear.py", "neighbors.py", "integrator.py")


def refresh() -> None:
    """Drop this package's numba cache files if any kernel source changed since they were written."""
    here = Path(__file__).resolve().parent
    digest = hashlib.sha256(b"".join((here / s).read_bytes() for s in SOURCES if (here / s).is_file()))
    caches = [here / "__pycache__"]
    user_dir = os.environ.get("NUMBA_CACHE_DIR")
    if user_dir:  # numba mirrors the source folder below $NUMBA_CACHE_DIR
        caches.append(Path(user_dir) / here.relative_to(here.anchor))
    for cache in caches:
        stamp = cache / "kernels.sha256"
        with contextlib.suppress(OSError):
            if stamp.is_file() and stamp.read_text() == digest.hexdigest():
                continue
            for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
                f.unlink(missing_ok=True)
            cache.mkdir(parents=True, exist_ok=True)
            stamp.write_text(digest.hexdigest())
