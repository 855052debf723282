"""Tunnel-following MPC: the condensed QP, its backends, the certificate and the solver."""

from tunnelqp.mpc.solver import MPCSolution, TunnelMPC

__all__ = ["MPCSolution", "TunnelMPC"]
