"""Tunnel-following MPC: build the condensed QP as a value, solve it, certify the input.

:mod:`~tunnelqp.mpc.qp` builds the QP (:func:`build_qp`), :mod:`~tunnelqp.mpc.backends` solves
it (one module per solver behind one interface), :mod:`~tunnelqp.mpc.certificate` certifies the
applied input on the exact model and :mod:`~tunnelqp.mpc.solver` runs the real-time iteration
(:class:`TunnelMPC`).  Design: ``docs/design/mpc.md``.
"""

from tunnelqp.mpc.backends import Backend, QPSolution, QPStatus, make_backend
from tunnelqp.mpc.certificate import certify_step, segment_certified
from tunnelqp.mpc.qp import QP, QPBuffers, QPStructure, build_qp, qp_structure
from tunnelqp.mpc.solver import FallbackReason, MPCSolution, MPCStatus, TunnelMPC

__all__ = ["QP", "Backend", "FallbackReason", "MPCSolution", "MPCStatus", "QPBuffers",
           "QPSolution", "QPStatus", "QPStructure", "TunnelMPC", "build_qp", "certify_step",
           "make_backend", "qp_structure", "segment_certified"]
