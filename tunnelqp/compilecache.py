"""First use: one line on stderr when tunnelqp's numba kernels are compiled, not loaded.

The hot loops are ``@numba.njit(cache=True)`` kernels.  On a machine (or with a fresh
``NUMBA_CACHE_DIR``) where they were never compiled, the first controller spends one to two
minutes of CPU compiling them into the on-disk cache; every later process loads them from it.
Without a word, that looks like a hang.

Numba broadcasts a ``"numba:compile"`` event (its public event API, :mod:`numba.core.event`)
exactly when a dispatcher misses its on-disk cache and starts compiling; a listener registered
at ``import tunnelqp`` prints one line at the first such event of a tunnelqp kernel, once per
process.  A warm cache never triggers it, nor do the user's own numba functions.
"""

from __future__ import annotations

import sys
from typing import Any, TextIO

from numba.core import event

__all__ = ["COLD_COMPILE_CPU_SECONDS", "CompileNotice", "install_compile_notice"]

#: CPU seconds of ``import tunnelqp`` + the first controller with a cold cache (measured on the
#: 2-core development machine, see docs/design/contract.md).
COLD_COMPILE_CPU_SECONDS = 100


class CompileNotice(event.Listener):
    """Prints one line at the first compilation of a kernel of ``package``."""

    def __init__(self, package: str = "tunnelqp", stream: TextIO | None = None) -> None:
        self.package = package
        self.stream = stream
        self.fired = False

    def on_start(self, ev: Any) -> None:
        if self.fired:
            return
        disp = (ev.data or {}).get("dispatcher")
        module = getattr(getattr(disp, "py_func", None), "__module__", "") or ""
        if module != self.package and not module.startswith(self.package + "."):
            return
        self.fired = True
        print(f"{self.package}: compiling the numba kernels once for this machine (about "
              f"{COLD_COMPILE_CPU_SECONDS} s of CPU; cached on disk for later runs) ...",
              file=self.stream if self.stream is not None else sys.stderr, flush=True)

    def on_end(self, ev: Any) -> None:
        pass


_installed: CompileNotice | None = None


def install_compile_notice() -> CompileNotice:
    """Register the process-wide :class:`CompileNotice` (idempotent); returns it."""
    global _installed
    if _installed is None:
        _installed = CompileNotice()
        event.register("numba:compile", _installed)
    return _installed
install_compile_notice()
