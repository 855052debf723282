"""How tunnelqp's numba kernels are compiled: once per signature, cached, with a notice.

Every hot loop is declared with :func:`kernel`: ``@numba.njit(cache=True)``, except that it
compiles one specialisation per argument types, not per constant value.  Numba types an
integer or bool constant passed from one kernel to another as a literal type
(``Literal[int](0)``); and while it infers a loop's types, a variable that starts as ``w = 0``
is first seen as that literal.
Each such call compiled the callee once more for the literal (and then again for ``int64``),
together with everything the callee calls: about a fifth of the cold compile time.
:func:`kernel` dispatchers resolve calls from other kernels with the literals widened to their
types (:func:`numba.core.types.unliteral`), so every callee compiles once per type signature.
Numba also compiles two wrappers with every signature: a C-callable one for first-class
function use (no kernel is passed as a value, so :func:`kernel` compiles none) and the CPython
one, which a kernel that only other kernels call never uses (``@kernel(internal=True)``:
:class:`InternalKernelDispatcher`).

On a machine (or with a fresh ``NUMBA_CACHE_DIR``) where the kernels were never compiled, the
first controller or star world of a process compiles every kernel the pipeline can call
(:func:`tunnelqp.world.warmup.ensure_warm`: not inside a budgeted step) into the on-disk cache,
about :data:`COLD_COMPILE_CPU_SECONDS` of CPU; every later process loads them from it.
Without a word, that looks like a hang.

Numba broadcasts a ``"numba:compile"`` event (its public event API, :mod:`numba.core.event`)
exactly when a dispatcher misses its on-disk cache and starts compiling; a listener registered
at ``import tunnelqp`` prints one line at the first such event of a tunnelqp kernel, once per
process.  A warm cache never triggers it, nor do the user's own numba functions.
"""

from __future__ import annotations

import sys
from typing import Any, TextIO

from numba.core import config, event, types
from numba.core.registry import CPUDispatcher

__all__ = ["COLD_COMPILE_CPU_SECONDS", "CompileNotice", "InternalKernelDispatcher",
           "KernelDispatcher", "install_compile_notice", "kernel"]

#: CPU seconds of ``import tunnelqp`` + the first controller with a cold cache (measured on the
#: shared 2-core development machine by scripts/bench_first_use.py, see docs/design/contract.md).
COLD_COMPILE_CPU_SECONDS = 70


class KernelDispatcher(CPUDispatcher):
    """A CPU dispatcher that types calls from other kernels without literal arguments.

    ``get_call_template`` is where numba resolves (and, when needed, compiles) the callee of a
    call inside a kernel being typed; the argument types are widened there, so a constant
    argument selects the ``int64`` / ``bool`` specialisation instead of compiling its own.
    """

    def get_call_template(self, args: tuple, kws: dict) -> Any:
        return super().get_call_template(tuple(types.unliteral(a) for a in args),
                                         {k: types.unliteral(v) for k, v in kws.items()})


class InternalKernelDispatcher(KernelDispatcher):
    """A kernel called only from other kernels: compiled without a Python entry point.

    Numba lowers two wrappers for every compiled signature besides the function itself: the
    CPython wrapper (unboxes the arguments, boxes the result) and the C-callable wrapper
    used when a kernel is passed as a first-class function.  A kernel called from other
    kernels uses neither (the caller calls the function directly and links in its code),
    yet the wrappers were typed, lowered, optimised and machine-compiled with it.  Without
    the CPython wrapper the compiled entry point has no code behind it, so a call from
    Python raises here instead of reaching it.
    """

    def __call__(self, *args: Any, **kws: Any) -> Any:
        name = f"{self.py_func.__module__}.{self.py_func.__qualname__}"
        raise TypeError(f"{name} is an internal kernel (@kernel(internal=True)): it is "
                        "compiled without a Python entry point; call it from a kernel")


def kernel(func: Any = None, *, internal: bool = False, **options: Any) -> Any:
    """``@kernel``, ``@kernel(internal=True)`` or ``@kernel(inline="always", ...)``: a cached
    nopython numba kernel.

    The same as ``@numba.njit(cache=True, **options)`` except for the literal widening of
    :class:`KernelDispatcher` and that no C-callable (first-class function) wrapper is
    compiled.  ``internal=True`` declares a kernel that only other kernels call
    (:class:`InternalKernelDispatcher`: no CPython wrapper either).  Under
    ``NUMBA_DISABLE_JIT=1`` the plain function is returned (as numba does).
    """

    def wrap(f: Any) -> Any:
        if config.DISABLE_JIT:
            return f
        cls = InternalKernelDispatcher if internal else KernelDispatcher
        opts = {"no_cfunc_wrapper": True, **options, "nopython": True}
        if internal:
            opts["no_cpython_wrapper"] = True
        disp = cls(py_func=f, locals={}, targetoptions=opts)
        disp.enable_caching()
        return disp

    return wrap if func is None else wrap(func)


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
