r"""Condensed QP of one real-time iteration (design: docs/design/mpc.md)."""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["condense"]


@numba.njit(cache=True)
def condense(A, B, T, ebar, wbar, u_prev, P_R, Q_prev, q_s, prox, ce, ucols, dscols,
              normals, c_tun, bidx, xlo, xhi, Xb, Sx, G, Dst, P, q, Arows, lrows, urows):
    """Condensed QP data around the guess (module docstring), written into the given buffers.

    A (N, nx, nx), B (N, nx, nu): stage Jacobians; T (N, 2) = r'(s_i), ebar (N, 2) = e_i at the
    guess (i = 1..N); Xb (N, nb) bounded states at the guess.  Outputs: Sx (N, nx, N nu) state
    sensitivities, G (N, 2, nw), Dst (N, nb, nw), P (nw, nw) full symmetric, q (nw,), the
    tunnel and state rows Arows (N M + N nb, nw) with their bounds lrows, urows.
    """
    N, nx, nu = B.shape[0], B.shape[1], B.shape[2]
    nw = wbar.size
    M = normals.shape[0]
    nb = bidx.size
    nun = N * nu
    # state sensitivities: S_k = dX_{k+1}/dU, S_k = A_k S_{k-1} + [0 .. B_k .. 0]
    Sx[:] = 0.0
    for k in range(N):
        if k > 0:
            for i in range(nx):
                for c in range(k * nu):
                    acc = 0.0
                    for m in range(nx):
                        acc += A[k, i, m] * Sx[k - 1, m, c]
                    Sx[k, i, c] = acc
        for i in range(nx):
            for c in range(nu):
                Sx[k, i, k * nu + c] = B[k, i, c]
    # e_{k+1} ~ ebar_k + G_k (w - wbar): G_k = [-H S_k | r'(s_{k+1}) on ds_j, j <= k]
    G[:] = 0.0
    for k in range(N):
        for r in range(2):
            for c in range(nun):
                G[k, r, ucols[c]] = -Sx[k, r, c]
            for j in range(k + 1):
                G[k, r, dscols[j]] = T[k, r]
    # cost: P = P_R + 2 ce G_N' G_N + prox I,  q = q_s + Q_prev u_prev + 2 ce G_N'(e_N - G_N wbar)
    Nl = N - 1
    r0 = ebar[Nl, 0]
    r1 = ebar[Nl, 1]
    for c in range(nw):
        r0 -= G[Nl, 0, c] * wbar[c]
        r1 -= G[Nl, 1, c] * wbar[c]
    for a in range(nw):
        ga0 = G[Nl, 0, a]
        ga1 = G[Nl, 1, a]
        for b in range(nw):
            P[a, b] = P_R[a, b] + 2.0 * ce * (ga0 * G[Nl, 0, b] + ga1 * G[Nl, 1, b])
        P[a, a] += prox
        acc = q_s[a] + 2.0 * ce * (ga0 * r0 + ga1 * r1) - prox * wbar[a]
        for c in range(u_prev.size):
            acc += Q_prev[a, c] * u_prev[c]
        q[a] = acc
    # tunnel rows n_j' (ebar_k + G_k (w - wbar)) <= c_tun
    for k in range(N):
        for j in range(M):
            row = k * M + j
            n0 = normals[j, 0]
            n1 = normals[j, 1]
            aw = 0.0
            for c in range(nw):
                v = n0 * G[k, 0, c] + n1 * G[k, 1, c]
                Arows[row, c] = v
                aw += v * wbar[c]
            lrows[row] = -np.inf
            urows[row] = c_tun - n0 * ebar[k, 0] - n1 * ebar[k, 1] + aw
    # bounded states: xlo <= Xb_k + Dst_k (w - wbar) <= xhi
    Dst[:] = 0.0
    for k in range(N):
        for b in range(nb):
            row = N * M + k * nb + b
            aw = 0.0
            for c in range(nun):
                v = Sx[k, bidx[b], c]
                Dst[k, b, ucols[c]] = v
                aw += v * wbar[ucols[c]]
            for c in range(nw):
                Arows[row, c] = Dst[k, b, c]
            off = aw - Xb[k, b]
            lrows[row] = xlo[b] + off
            urows[row] = xhi[b] + off

