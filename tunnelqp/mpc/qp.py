r"""The condensed QP of one real-time iteration, built as a value.

Around a guess :math:`\bar w = (\bar u_i, \Delta\bar s_i)_{i<N}` rolled out on the exact model
(:math:`\bar x_0 = x`, :math:`\bar x_{i+1} = f(\bar x_i, \bar u_i)`), the states are eliminated
(condensing): with the stage Jacobians :math:`A_i, B_i`,

.. math::

    \delta x_{k+1} = S_k\,\delta u,\qquad S_k = A_k S_{k-1} + [0 \cdots B_k \cdots 0],

and the tracking error :math:`e_k = \hat r(s_k) - H x_k` is linearised as
:math:`e_k \approx \bar e_k + G_k (w - \bar w)`, :math:`G_k = [-H S_{k-1} \mid \hat r'(\bar s_k)
\text{ on } \Delta s_j, j < k]`.  The QP in :math:`w \in \mathbb R^{N(n_u+1)}` is

.. math::

    \min_w\ \tfrac12 w^T P w + q^T w \quad\text{s.t.}\quad l \le A w \le u,

    P = P_R + 2 \textstyle\sum_k c_{w,k} G_k^T G_k + \lambda I,\qquad
    q = q_s + Q_{prev} u_{-1} + 2 \textstyle\sum_k c_{w,k} G_k^T(\bar e_k - G_k \bar w)
        - \lambda \bar w,

with :math:`c_w = (0, \dots, 0, c_e)` (the paper's terminal cost; the arrival adds weights on
the other stages, optionally measured from a target point instead of the path, see
:func:`build_qp`), :math:`P_R` the input-rate weight :math:`\sum_i \Delta u_i^T R \Delta u_i`
written in :math:`w`, :math:`q_s` the progress gradient (:math:`-c_s` on every increment for the
paper's :math:`-c_s s_N`), :math:`\lambda` = ``prox`` (a proximal term
that keeps the QP strictly convex and vanishes at an SQP fixed point).  The rows of
:math:`A` are, in this order: the box of :math:`w` (``nw`` rows, the identity), the row
:math:`\sum_i \Delta s_i \le s_{max}`, the tunnel rows
:math:`n_j^T(\bar e_k + G_k(w - \bar w)) \le e_{max}\cos(\pi/M)` (``N M`` rows, ``M``
facets of the inscribed polygon) and the linearised finite state bounds (``N nb`` rows).

:class:`QPStructure` is the part fixed by the robot and the parameters (built once per
:class:`~tunnelqp.mpc.TunnelMPC`), :func:`build_qp` the part of one iteration.  One numba
kernel (:func:`condense`) fills every array without allocating; the design notes are in
``docs/design/mpc.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from tunnelqp.compilecache import kernel
from tunnelqp.errors import InvalidRobotError

__all__ = ["QP", "QPBuffers", "QPStructure", "build_qp", "condense", "position_index",
           "qp_structure"]


def position_index(robot: Any) -> np.ndarray:
    """State indices of the position, read from the robot's selector ``H`` (``h(x) = H x``).

    The condensed QP needs :math:`H` to select two state components (true of every robot of
    :mod:`tunnelqp.robots`); a robot without ``H`` is taken to have the position first.

    >>> from tunnelqp.robots import Unicycle
    >>> position_index(Unicycle(radius=0.25)).tolist()
    [0, 1]
    """
    H = getattr(robot, "H", None)
    if H is None:
        return np.array([0, 1], dtype=np.int64)
    H = np.asarray(H, dtype=float)
    if H.shape != (2, robot.nx) or not np.all((H == 0.0) | (H == 1.0)) or np.any(
            H.sum(axis=1) != 1.0) or np.any(H.sum(axis=0) > 1.0):
        raise InvalidRobotError(f"TunnelMPC: robot {robot!r}: H must select two state "
                                f"components (h(x) = H x), got {H.tolist()}")
    return np.argmax(H, axis=1).astype(np.int64)


@dataclass(frozen=True, eq=False)
class QPStructure:
    r"""The fixed part of the condensed QP (robot, horizon, weights, tunnel polygon).

    Attributes
    ----------
    N, nx, nu : int
        Horizon and robot dimensions.
    W, nw : int
        Variables per stage (:math:`n_u + 1`) and in all (:math:`N W`); ``w`` is laid out
        stage by stage, :math:`(u_0, \Delta s_0, u_1, \dots)`.
    m : int
        Rows of ``A``: ``nw`` box + 1 (:math:`s_N`) + ``N M`` tunnel + ``N nb`` state rows.
    facets : int
        :math:`M`, facets of the polygon.
    tunnel : str
        ``"polygon"`` or ``"socp"`` (the polygon rows are built either way).
    cfac : float
        :math:`\cos(\pi/M)` for the polygon (the inscribed polygon's apothem), else 1.
    pos : ndarray of int, shape (2,)
        State indices of the position (from ``robot.H``).
    pos_sel : slice or ndarray of int
        The same as an index for ``X[:, pos_sel]`` (a slice when the indices are adjacent,
        as for every robot of :mod:`tunnelqp.robots`: a view, no copy).
    u_cols, ds_cols : ndarray of int
        Columns of the inputs and of the increments in ``w``.
    bidx, xlo, xhi : ndarray
        Indices and finite bounds of the bounded states (``nb = bidx.size``).
    w_lo, w_hi : ndarray, shape (nw,)
        Box of ``w`` (input box, :math:`\Delta s \in [0, 1]`).
    P_R, Q_prev, q_s : ndarray
        Input-rate Hessian, its coupling to :math:`u_{-1}` and the progress gradient.
    csw : ndarray, shape (N,)
        Progress weights of :math:`s_1..s_N`: the objective's progress term is
        :math:`-\sum_i c_{s,i} s_i` (the paper: :math:`c_s` on :math:`s_N` only), hence
        ``q_s`` on :math:`\Delta s_j` is :math:`-\sum_{i > j} c_{s,i}`.
    ce, prox : float
        Terminal-error weight and proximal weight.
    dependency : ndarray of bool, shape (N, nw)
        Stage ``k`` (state :math:`x_{k+1}`) depends on the variables of stages ``j <= k``.
    A_mask : ndarray of bool, shape (m, nw)
        Structural pattern of ``A`` (fixed; sparse backends store it in full).
    facet_angles : ndarray, shape (M,)
        Default facet normal angles :math:`2\pi j/M`.
    """

    N: int
    nx: int
    nu: int
    W: int
    nw: int
    m: int
    facets: int
    tunnel: str
    cfac: float
    pos: np.ndarray
    pos_sel: slice | np.ndarray
    u_cols: np.ndarray
    ds_cols: np.ndarray
    bidx: np.ndarray
    xlo: np.ndarray
    xhi: np.ndarray
    w_lo: np.ndarray
    w_hi: np.ndarray
    P_R: np.ndarray
    Q_prev: np.ndarray
    q_s: np.ndarray
    csw: np.ndarray
    ce: float
    prox: float
    dependency: np.ndarray
    A_mask: np.ndarray
    facet_angles: np.ndarray

    @property
    def nb(self) -> int:
        """Number of bounded state components."""
        return int(self.bidx.size)

    @property
    def rows_tunnel(self) -> slice:
        """Rows of ``A`` of the tunnel polygon."""
        return slice(self.nw + 1, self.nw + 1 + self.N * self.facets)

    @property
    def rows_state(self) -> slice:
        """Rows of ``A`` of the linearised state bounds."""
        return slice(self.nw + 1 + self.N * self.facets, self.m)

    def polygon_normals(self, phi: float = 0.0) -> np.ndarray:
        """Facet normals :math:`(\\cos, \\sin)(2\\pi j/M + \\phi)`, shape (M, 2)."""
        ang = self.facet_angles + phi if phi != 0.0 else self.facet_angles
        return np.column_stack([np.cos(ang), np.sin(ang)])


def qp_structure(robot: Any, *, N: int, R: Any, cs: float, ce: float, prox: float,
                 facets: int, tunnel: str, cs_stage: float = 0.0) -> QPStructure:
    """The fixed structure of the condensed QP for ``robot`` (parameters already validated).

    ``cs_stage`` spreads a progress weight :math:`c_{s,stage}/N` over every stage
    (:class:`~tunnelqp.mpc.solver.TunnelMPC`); 0 is the paper's :math:`-c_s s_N`.
    """
    nu, nx = int(robot.nu), int(robot.nx)
    W = nu + 1
    nw = N * W
    u_cols = (np.arange(N)[:, None] * W + np.arange(nu)[None, :]).ravel()
    ds_cols = np.arange(N) * W + nu
    M = int(facets)
    x_min = np.asarray(robot.x_min, dtype=float)
    x_max = np.asarray(robot.x_max, dtype=float)
    bidx = np.flatnonzero(np.isfinite(x_min) | np.isfinite(x_max))
    nb = bidx.size
    w_lo = np.tile(np.append(np.asarray(robot.u_min, float), 0.0), N)
    w_hi = np.tile(np.append(np.asarray(robot.u_max, float), 1.0), N)
    low = np.tril(np.ones((N, N), dtype=bool))
    dep = low[:, np.repeat(np.arange(N), W)]  # (N, nw)
    # difference operator: du = D w - d0
    D = np.zeros((N * nu, nw))
    for i in range(N):
        D[i * nu:(i + 1) * nu, u_cols[i * nu:(i + 1) * nu]] = np.eye(nu)
        if i > 0:
            D[i * nu:(i + 1) * nu, u_cols[(i - 1) * nu:i * nu]] = -np.eye(nu)
    Rbar = np.tile(np.asarray(R, dtype=float), N)
    # s_i = sum_{j < i} ds_j: ds_j carries the progress weights of all stages after it
    csw = np.full(N, float(cs_stage) / N)
    csw[-1] += cs
    q_s = np.zeros(nw)
    q_s[ds_cols] = -np.cumsum(csw[::-1])[::-1]
    m = nw + 1 + N * M + N * nb
    mask = np.zeros((m, nw), dtype=bool)
    mask[np.arange(nw), np.arange(nw)] = True
    mask[nw, ds_cols] = True
    r0 = nw + 1
    mask[r0:r0 + N * M] = np.repeat(dep, M, axis=0)
    if nb:
        mask[r0 + N * M:] = np.repeat(dep, nb, axis=0)
    pos = position_index(robot)
    pos_sel = slice(int(pos[0]), int(pos[0]) + 2) if pos[1] == pos[0] + 1 else pos
    return QPStructure(
        N=N, nx=nx, nu=nu, W=W, nw=nw, m=m, facets=M, tunnel=tunnel,
        cfac=math.cos(math.pi / M) if tunnel == "polygon" else 1.0, pos=pos, pos_sel=pos_sel,
        u_cols=u_cols, ds_cols=ds_cols, bidx=bidx, xlo=x_min[bidx], xhi=x_max[bidx],
        w_lo=w_lo, w_hi=w_hi, P_R=2.0 * D.T @ (Rbar[:, None] * D),
        Q_prev=-2.0 * (D.T * Rbar)[:, :nu], q_s=q_s, csw=csw, ce=float(ce), prox=float(prox),
        dependency=dep, A_mask=mask, facet_angles=2.0 * np.pi * np.arange(M) / M,
    )


class QPBuffers:
    """Preallocated arrays that :func:`build_qp` fills in place (no allocation per step).

    A :class:`QP` built into buffers shares their arrays: it stays valid until the next
    :func:`build_qp` into the same buffers (``QP.copy()`` keeps one).
    """

    def __init__(self, st: QPStructure) -> None:
        N, nw, nb = st.N, st.nw, st.nb
        self.P = np.zeros((nw, nw))
        self.q = np.zeros(nw)
        self.A = np.zeros((st.m, nw))
        self.A[np.arange(nw), np.arange(nw)] = 1.0
        self.A[nw, st.ds_cols] = 1.0
        self.l = np.full(st.m, -np.inf)
        self.u = np.full(st.m, np.inf)
        self.l[:nw], self.u[:nw] = st.w_lo, st.w_hi
        self.Sx = np.zeros((N, st.nx, N * st.nu))
        self.G = np.zeros((N, 2, nw))
        self.Dst = np.zeros((N, nb, nw))
        self.ebar = np.zeros((N, 2))
        # views of the rows the kernel writes (tunnel and state rows)
        self.A_rows = self.A[nw + 1:]
        self.l_rows = self.l[nw + 1:]
        self.u_rows = self.u[nw + 1:]


class QP(NamedTuple):
    r"""One condensed QP, :math:`\min \tfrac12 w^TPw + q^Tw` s.t. :math:`l \le Aw \le u`.

    An immutable value (a named tuple: built once per real-time iteration, so it must be
    cheap to make; a frozen dataclass of this size costs several microseconds).

    Attributes
    ----------
    P : ndarray, shape (nw, nw)
        Full symmetric Hessian.
    q : ndarray, shape (nw,)
    A : ndarray, shape (m, nw)
        Dense rows (box, :math:`s_N`, tunnel, state; see :class:`QPStructure`).
    l, u : ndarray, shape (m,)
        Row bounds (``-inf`` / ``inf`` where absent).
    G : ndarray, shape (N, 2, nw)
        Linearised tracking errors :math:`e_k \approx \bar e_k + G_k(w - \bar w)`, k = 1..N.
    ebar : ndarray, shape (N, 2)
        :math:`\bar e_k` at the guess.
    Dst : ndarray, shape (N, nb, nw)
        Sensitivities of the bounded states.
    Xb : ndarray, shape (N, nb)
        Bounded states at the guess.
    wbar : ndarray, shape (nw,)
        The guess (flat).
    Xbar : ndarray, shape (N + 1, nx)
        Guess states (the linearisation point of the dynamics).
    T : ndarray, shape (N, 2)
        Path tangents :math:`\hat r'(\bar s_k)`, k = 1..N.
    u_prev : ndarray, shape (nu,)
        Last applied input :math:`u_{-1}`.
    normals : ndarray, shape (M, 2)
        Facet normals of the tunnel polygon.
    e_max, s_max : float
        Tunnel radius and bound of the path coordinate.
    structure : QPStructure
    """

    P: np.ndarray
    q: np.ndarray
    A: np.ndarray
    l: np.ndarray
    u: np.ndarray
    G: np.ndarray
    ebar: np.ndarray
    Dst: np.ndarray
    Xb: np.ndarray
    wbar: np.ndarray
    Xbar: np.ndarray
    T: np.ndarray
    u_prev: np.ndarray
    normals: np.ndarray
    e_max: float
    s_max: float
    structure: QPStructure

    def copy(self) -> QP:
        """A QP owning its arrays (independent of the buffers it was built into)."""
        arrays = {k: getattr(self, k).copy() for k in ("P", "q", "A", "l", "u", "G", "ebar",
                                                        "Dst", "Xb", "wbar", "Xbar", "T", "u_prev",
                                                        "normals")}
        return self._replace(**arrays)

    def residual(self, w: Any) -> float:
        """Largest violation of :math:`l \\le Aw \\le u` at ``w`` (<= 0: feasible)."""
        Aw = self.A @ np.asarray(w, dtype=float).ravel()
        with np.errstate(invalid="ignore"):
            return float(max(np.max(Aw - self.u), np.max(self.l - Aw)))

    def objective(self, w: Any) -> float:
        """:math:`\\tfrac12 w^TPw + q^Tw`."""
        w = np.asarray(w, dtype=float).ravel()
        return float(0.5 * w @ self.P @ w + self.q @ w)


def build_qp(st: QPStructure, *, A: np.ndarray, B: np.ndarray, r: np.ndarray, T: np.ndarray,
             Xbar: np.ndarray, wbar: np.ndarray, u_prev: np.ndarray, normals: np.ndarray,
             e_max: float, s_max: float, buffers: QPBuffers | None = None,
             cw: np.ndarray | None = None, target: np.ndarray | None = None) -> QP:
    r"""The condensed QP around the guess ``(wbar, Xbar)`` (see the module docstring).

    Parameters
    ----------
    st : QPStructure
    A, B : ndarray, shapes (N, nx, nx), (N, nx, nu)
        Stage Jacobians of the exact model at the guess.
    r, T : ndarray, shape (N, 2)
        :math:`\hat r(\bar s_k)` and :math:`\hat r'(\bar s_k)`, k = 1..N.
    Xbar : ndarray, shape (N + 1, nx)
        Guess states (``Xbar[0]`` the current state).
    wbar : ndarray, shape (N, nu + 1)
        Guess inputs and increments.
    u_prev : ndarray, shape (nu,)
        Last applied input :math:`u_{-1}`.
    normals : ndarray, shape (M, 2)
        Facet normals of the tunnel polygon.
    e_max, s_max : float
        Tunnel radius and bound of the path coordinate.
    buffers : QPBuffers, optional
        Fill these in place (fast path); default: fresh arrays.
    cw : ndarray, shape (N,), optional
        Error weights of the stages 1..N, cost :math:`\sum_k c_{w,k}\|e_k\|^2`
        (Gauss-Newton); default the paper's terminal cost :math:`(0, \dots, 0, c_e)`.
    target : ndarray, shape (2,), optional
        Measure these error costs from ``target`` instead of the path,
        :math:`e^c_k = \text{target} - h(x_k)` (the path-coordinate columns drop out of their
        Gauss-Newton rows); the tunnel rows always use the path.

    Returns
    -------
    QP

    Examples
    --------
    A unicycle at rest, standing-still guess, straight path along x:

    >>> import numpy as np
    >>> from tunnelqp.robots import Unicycle
    >>> robot = Unicycle(radius=0.25)
    >>> st = qp_structure(robot, N=3, R=(250.0, 2.5), cs=500.0, ce=100.0, prox=0.1,
    ...                   facets=8, tunnel="polygon")
    >>> x = np.zeros(3)
    >>> wbar = np.zeros((3, 3))
    >>> Xbar = np.zeros((4, 3))
    >>> A, B = robot.stage_jacobians(Xbar, wbar[:, :2], 0.2)
    >>> qp = build_qp(st, A=A, B=B, r=np.zeros((3, 2)), T=np.tile([0.1, 0.0], (3, 1)),
    ...               Xbar=Xbar, wbar=wbar, u_prev=np.zeros(2),
    ...               normals=st.polygon_normals(), e_max=0.2, s_max=3.0)
    >>> qp.P.shape, qp.A.shape  # 9 box rows + the s_N row + 3 stages x 8 facets
    ((9, 9), (34, 9))
    >>> qp.residual(wbar) <= 0.0  # the stand-still guess is feasible
    True
    """
    buf = buffers if buffers is not None else QPBuffers(st)
    nw = st.nw
    ebar = buf.ebar
    np.subtract(r, Xbar[1:, st.pos_sel], out=ebar)
    Xb = np.ascontiguousarray(Xbar[1:, st.bidx])
    wflat = wbar.ravel()
    if cw is None:
        cw = np.zeros(st.N)
        cw[-1] = st.ce
    tgt = target is not None
    etgt = np.ascontiguousarray(np.asarray(target, dtype=float) - Xbar[1:, st.pos_sel]) \
        if tgt else ebar
    condense(A, B, T, ebar, wflat, u_prev, st.P_R, st.Q_prev, st.q_s, st.prox, cw, tgt, etgt,
             st.u_cols, st.ds_cols, st.pos, normals, st.cfac * e_max, st.bidx, st.xlo, st.xhi,
             Xb, buf.Sx, buf.G, buf.Dst, buf.P, buf.q, buf.A_rows, buf.l_rows, buf.u_rows)
    buf.u[nw] = s_max
    return QP(P=buf.P, q=buf.q, A=buf.A, l=buf.l, u=buf.u, G=buf.G, ebar=ebar, Dst=buf.Dst,
              Xb=Xb, wbar=wflat, Xbar=Xbar, T=T, u_prev=u_prev, normals=normals,
              e_max=float(e_max), s_max=float(s_max), structure=st)


@kernel
def condense(A, B, T, ebar, wbar, u_prev, P_R, Q_prev, q_s, prox, cw, tgt, etgt, ucols, dscols,
             pos, normals, c_tun, bidx, xlo, xhi, Xb, Sx, G, Dst, P, q, Arows, lrows, urows):
    """Condensed QP data around the guess, written into the given buffers (see the module).

    A (N, nx, nx), B (N, nx, nu): stage Jacobians; pos (2,) the state indices of h(x) = Hx;
    T (N, 2) = r'(s_i), ebar (N, 2) = e_i at the
    guess (i = 1..N); Xb (N, nb) bounded states at the guess; cw (N,) error weights of the
    stages, measured from the path, or (tgt) from a target with etgt (N, 2) = target - p_i.
    Outputs: Sx (N, nx, N nu) state sensitivities, G (N, 2, nw), Dst (N, nb, nw), P (nw, nw)
    full symmetric, q (nw,), the tunnel and state rows Arows (N M + N nb, nw) with their bounds
    lrows, urows.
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
                G[k, r, ucols[c]] = -Sx[k, pos[r], c]
            for j in range(k + 1):
                G[k, r, dscols[j]] = T[k, r]
    # cost: P = P_R + 2 sum_k cw_k Gc_k' Gc_k + prox I,
    #       q = q_s + Q_prev u_prev + 2 sum_k cw_k Gc_k'(ec_k - Gc_k wbar),
    # Gc_k = G_k and ec_k = ebar_k, or with a target: G_k without its ds columns, etgt_k
    for a in range(nw):
        for b in range(nw):
            P[a, b] = P_R[a, b]
        P[a, a] += prox
        acc = q_s[a] - prox * wbar[a]
        for c in range(u_prev.size):
            acc += Q_prev[a, c] * u_prev[c]
        q[a] = acc
    Wst = nu + 1  # variables per stage; column c is an increment iff c % Wst == nu
    for k in range(N):
        ck = cw[k]
        if ck == 0.0:
            continue
        r0 = etgt[k, 0] if tgt else ebar[k, 0]
        r1 = etgt[k, 1] if tgt else ebar[k, 1]
        for c in range(nw):
            if not (tgt and c % Wst == nu):
                r0 -= G[k, 0, c] * wbar[c]
                r1 -= G[k, 1, c] * wbar[c]
        for a in range(nw):
            if tgt and a % Wst == nu:
                continue
            ga0 = G[k, 0, a]
            ga1 = G[k, 1, a]
            if ga0 == 0.0 and ga1 == 0.0:
                continue
            for b in range(nw):
                if not (tgt and b % Wst == nu):
                    P[a, b] += 2.0 * ck * (ga0 * G[k, 0, b] + ga1 * G[k, 1, b])
            q[a] += 2.0 * ck * (ga0 * r0 + ga1 * r1)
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

