"""RNEA, CRBA, ABA and the tree-sparse LTDL solve, unrolled over a `tree.Tree` on scalars.

Featherstone, *Rigid Body Dynamics Algorithms* (2008): RNEA Table 5.1, CRBA Table 6.2, ABA
Table 7.1, LTDL factorisation and back-substitution Tables 6.3–6.4, in body computation
frames where S_i = e_z (angular for rotational joints, linear for prismatic ones), so every
product with S is a component pick. Motions are (ω, v), forces (n, f) with n about the
frame origin. Per body the motion transform parent → child is: shift by the placement p,
rotate by the fixed Rᵀ, then the joint (rotate by Rz(q)ᵀ or shift by q e_z).

Every function takes *row accessors* (``x[i]`` is coordinate i of every sample; ``None`` for
an identically zero input, which the folding then removes) and returns per-sample scalars,
so the same code traces to XLA, to Pallas and to C++ (see `scalar`).
"""

from __future__ import annotations

from typing import NamedTuple

from lietorch_cartan.dynamics._fast import scalar as s
from lietorch_cartan.dynamics._fast.scalar import Scalar, Vec3
from lietorch_cartan.dynamics._fast.tree import ROTATIONAL, Body, Tree

Sym6 = tuple[Scalar, Scalar, Scalar, Scalar, Scalar, Scalar]  # (xx, yy, zz, xy, xz, yz)
Mat3 = tuple[Vec3, Vec3, Vec3]


class Motion(NamedTuple):
    w: Vec3
    v: Vec3


class Force(NamedTuple):
    n: Vec3
    f: Vec3


class Joint(NamedTuple):
    """Per-sample joint state: (cos, sin) of a rotational joint's angle, or a prismatic offset."""

    c: Scalar = 1.0
    sn: Scalar = 0.0
    d: Scalar = 0.0


ZERO_MOTION = Motion(s.ZERO3, s.ZERO3)
ZERO_FORCE = Force(s.ZERO3, s.ZERO3)


def row(x, i: int) -> Scalar:
    return 0.0 if x is None else x[i]


def joint_states(tree: Tree, q) -> list[Joint]:
    out = []
    for i, b in enumerate(tree.bodies):
        if b.kind == ROTATIONAL:
            sn, c = s.sincos(q[i])
            out.append(Joint(c=c, sn=sn))
        else:
            out.append(Joint(d=q[i]))
    return out


# -- spatial building blocks ------------------------------------------------------------------
def motion_to_child(b: Body, j: Joint, m: Motion) -> Motion:
    """X_i m: a motion in the parent frame expressed in body i's frame."""
    w, v = m.w, s.add3(m.v, s.cross(m.w, b.p))
    w, v = s.matTvec(b.R, w), s.matTvec(b.R, v)
    if b.kind == ROTATIONAL:
        return Motion(s.rotzT(j.c, j.sn, w), s.rotzT(j.c, j.sn, v))
    return Motion(w, s.add3(v, s.scale3(j.d, s.cross_ez(w))))


def force_to_parent(b: Body, j: Joint, F: Force) -> Force:
    """X_iᵀ F: a force in body i's frame expressed in the parent frame."""
    n, f = F
    if b.kind == ROTATIONAL:
        n, f = s.rotz(j.c, j.sn, n), s.rotz(j.c, j.sn, f)
    else:
        n = s.add3(n, s.scale3(j.d, s.ez_cross(f)))
    n, f = s.matvec(b.R, n), s.matvec(b.R, f)
    return Force(s.add3(n, s.cross(b.p, f)), f)


def add_S(b: Body, m: Motion, x: Scalar) -> Motion:
    """m + S x."""
    if b.kind == ROTATIONAL:
        return Motion((m.w[0], m.w[1], s.add(m.w[2], x)), m.v)
    return Motion(m.w, (m.v[0], m.v[1], s.add(m.v[2], x)))


def cross_S(b: Body, m: Motion, x: Scalar) -> Motion:
    """m × (S x)."""
    if s.is_zero(x):
        return ZERO_MOTION
    if b.kind == ROTATIONAL:
        return Motion(s.scale3(x, s.cross_ez(m.w)), s.scale3(x, s.cross_ez(m.v)))
    return Motion(s.ZERO3, s.scale3(x, s.cross_ez(m.w)))


def S_dot(b: Body, F: Force) -> Scalar:
    """Sᵀ F."""
    return F.n[2] if b.kind == ROTATIONAL else F.f[2]


def motion_add(a: Motion, b: Motion) -> Motion:
    return Motion(s.add3(a.w, b.w), s.add3(a.v, b.v))


def force_add(a: Force, b: Force) -> Force:
    return Force(s.add3(a.n, b.n), s.add3(a.f, b.f))


def force_dot(F: Force, m: Motion) -> Scalar:
    return s.add(s.dot3(F.n, m.w), s.dot3(F.f, m.v))


def cross_force(v: Motion, F: Force) -> Force:
    """v ×* F = (ω × n + v × f, ω × f)."""
    return Force(s.add3(s.cross(v.w, F.n), s.cross(v.v, F.f)), s.cross(v.w, F.f))


def symvec(S: Sym6, x: Vec3) -> Vec3:
    xx, yy, zz, xy, xz, yz = S
    return (s.lin((xx, xy, xz), x), s.lin((xy, yy, yz), x), s.lin((xz, yz, zz), x))


def sym_full(S: Sym6) -> Mat3:
    xx, yy, zz, xy, xz, yz = S
    return ((xx, xy, xz), (xy, yy, yz), (xz, yz, zz))


def sym_of(M: Mat3) -> Sym6:
    return (M[0][0], M[1][1], M[2][2], M[0][1], M[0][2], M[1][2])


def matmul3(A, B) -> Mat3:
    return tuple(tuple(s.lin(A[r], (B[0][k], B[1][k], B[2][k])) for k in range(3))
                 for r in range(3))  # type: ignore[return-value]


def transpose3(A) -> Mat3:
    return tuple(tuple(A[k][r] for k in range(3)) for r in range(3))  # type: ignore[return-value]


def congruence(R, A, symmetric: bool):
    """R A Rᵀ (A a Sym6 if symmetric, else a Mat3)."""
    full = matmul3(matmul3(R, sym_full(A) if symmetric else A), transpose3(R))
    return sym_of(full) if symmetric else full


def rotz_matrix(c: Scalar, sn: Scalar) -> Mat3:
    return ((c, s.sub(0.0, sn), 0.0), (sn, c, 0.0), (0.0, 0.0, 1.0))


def sym_rotz(c: Scalar, sn: Scalar, S: Sym6) -> Sym6:
    """Rz S Rzᵀ for symmetric S, with the angle-doubling structure written out."""
    xx, yy, zz, xy, xz, yz = S
    cc, ss, cs = s.mul(c, c), s.mul(sn, sn), s.mul(c, sn)
    cs2xy = s.mul(s.add(cs, cs), xy)
    return (s.add(s.sub(s.mul(cc, xx), cs2xy), s.mul(ss, yy)),
            s.add(s.add(s.mul(ss, xx), cs2xy), s.mul(cc, yy)),
            zz,
            s.add(s.mul(cs, s.sub(xx, yy)), s.mul(s.sub(cc, ss), xy)),
            s.sub(s.mul(c, xz), s.mul(sn, yz)),
            s.add(s.mul(sn, xz), s.mul(c, yz)))


def skew(p: Vec3) -> Mat3:
    return ((0.0, s.sub(0.0, p[2]), p[1]), (p[2], 0.0, s.sub(0.0, p[0])),
            (s.sub(0.0, p[1]), p[0], 0.0))


# -- rigid-body inertias (m, h = m c, I about the origin) ----------------------------------------
class Rigid(NamedTuple):
    m: Scalar
    h: Vec3
    I: Sym6


def rigid(b: Body) -> Rigid:
    return Rigid(b.m, b.h, b.Io)


def rigid_add(a: Rigid, b: Rigid) -> Rigid:
    return Rigid(s.add(a.m, b.m), s.add3(a.h, b.h), tuple(s.add(x, y) for x, y in zip(a.I, b.I)))  # type: ignore[arg-type]


def rigid_times(Y: Rigid, m: Motion) -> Force:
    """Y m = (I ω + h × v, m v + ω × h)."""
    return Force(s.add3(symvec(Y.I, m.w), s.cross(Y.h, m.v)),
                 s.add3(s.scale3(Y.m, m.v), s.cross(m.w, Y.h)))


def rigid_shift(Y: Rigid, p: Vec3) -> Rigid:
    """The same inertia about a frame's origin that sees ours at p (axes parallel)."""
    ph2 = s.mul(2.0, s.dot3(p, Y.h))
    pp = s.dot3(p, p)
    diag = s.add(s.mul(Y.m, pp), ph2)
    I = list(Y.I)
    for k, (a, c) in enumerate(((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))):
        term = s.add(s.mul(Y.m, s.mul(p[a], p[c])), s.add(s.mul(p[a], Y.h[c]), s.mul(Y.h[a], p[c])))
        I[k] = s.sub(s.add(I[k], diag) if a == c else I[k], term)
    return Rigid(Y.m, s.add3(Y.h, s.scale3(Y.m, p)), tuple(I))  # type: ignore[arg-type]


def rigid_to_parent(b: Body, j: Joint, Y: Rigid) -> Rigid:
    if b.kind == ROTATIONAL:
        Y = Rigid(Y.m, s.rotz(j.c, j.sn, Y.h), sym_rotz(j.c, j.sn, Y.I))
    else:
        Y = rigid_shift(Y, (0.0, 0.0, j.d))
    Y = Rigid(Y.m, s.matvec(b.R, Y.h), congruence(b.R, Y.I, True))
    return rigid_shift(Y, b.p)


# -- articulated inertias: [[A, B], [Bᵀ, C]], A and C symmetric ------------------------------------
class Artic(NamedTuple):
    A: Sym6
    B: Mat3
    C: Sym6


def artic_of(b: Body) -> Artic:
    return Artic(b.Io, skew(b.h), (b.m, b.m, b.m, 0.0, 0.0, 0.0))


def artic_times(IA: Artic, m: Motion) -> Force:
    Bt = transpose3(IA.B)
    return Force(s.add3(symvec(IA.A, m.w), s.matvec(IA.B, m.v)),
                 s.add3(s.matvec(Bt, m.w), symvec(IA.C, m.v)))


def artic_add(a: Artic, b: Artic) -> Artic:
    return Artic(tuple(s.add(x, y) for x, y in zip(a.A, b.A)),  # type: ignore[arg-type]
                 tuple(s.add3(x, y) for x, y in zip(a.B, b.B)),  # type: ignore[arg-type]
                 tuple(s.add(x, y) for x, y in zip(a.C, b.C)))  # type: ignore[arg-type]


def artic_shift(IA: Artic, p: Vec3) -> Artic:
    """Tᵀ IA T for the motion shift T = [[1, 0], [−[p]×, 1]]:
    A − (B P + (B P)ᵀ) − P C P, B + P C, C with P = [p]×."""
    P = skew(p)
    BP = matmul3(IA.B, P)
    PCP = matmul3(P, matmul3(sym_full(IA.C), P))
    A = tuple(s.sub(s.sub(x, s.add(BP[a][c], BP[c][a])), PCP[a][c])
              for x, (a, c) in zip(IA.A, ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))))
    PC = matmul3(P, sym_full(IA.C))
    B = tuple(tuple(s.add(IA.B[r][k], PC[r][k]) for k in range(3)) for r in range(3))
    return Artic(A, B, IA.C)  # type: ignore[arg-type]


def artic_rotate(IA: Artic, R) -> Artic:
    return Artic(congruence(R, IA.A, True), congruence(R, IA.B, False), congruence(R, IA.C, True))


def artic_to_parent(b: Body, j: Joint, IA: Artic) -> Artic:
    if b.kind == ROTATIONAL:
        IA = Artic(sym_rotz(j.c, j.sn, IA.A), congruence(rotz_matrix(j.c, j.sn), IA.B, False),
                   sym_rotz(j.c, j.sn, IA.C))
    else:
        IA = artic_shift(IA, (0.0, 0.0, j.d))
    return artic_shift(artic_rotate(IA, b.R), b.p)


def artic_column(b: Body, IA: Artic) -> Force:
    """U = IA S."""
    A, B, C = IA
    if b.kind == ROTATIONAL:
        return Force((A[4], A[5], A[2]), B[2])
    return Force((B[0][2], B[1][2], B[2][2]), (C[4], C[5], C[2]))


def artic_minus_outer(IA: Artic, U: Force, W: Force) -> Artic:
    """IA − U Wᵀ for W = U / D (symmetric result)."""
    idx = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
    A = tuple(s.sub(x, s.mul(U.n[a], W.n[c])) for x, (a, c) in zip(IA.A, idx))
    C = tuple(s.sub(x, s.mul(U.f[a], W.f[c])) for x, (a, c) in zip(IA.C, idx))
    B = tuple(tuple(s.sub(IA.B[r][k], s.mul(U.n[r], W.f[k])) for k in range(3)) for r in range(3))
    return Artic(A, B, C)  # type: ignore[arg-type]


# -- the algorithms ---------------------------------------------------------------------------
def base_acceleration(gravity: Vec3) -> Motion:
    return Motion(s.ZERO3, tuple(s.sub(0.0, g) for g in gravity))  # type: ignore[arg-type]


def velocities(tree: Tree, joints, qd) -> list[Motion]:
    vel: list[Motion] = []
    for i, b in enumerate(tree.bodies):
        vp = vel[b.parent] if b.parent >= 0 else ZERO_MOTION
        vel.append(s.fence(add_S(b, motion_to_child(b, joints[i], vp), row(qd, i))))
    return vel


def rnea(tree: Tree, q, qd, qdd, gravity: Vec3, joints=None) -> list[Scalar]:
    """τ_i = S_iᵀ F_i, F_i = f_i + Σ_children X_cᵀ F_c, f_i = I_i a_i + v_i ×* I_i v_i."""
    joints = joint_states(tree, q) if joints is None else joints
    vel = velocities(tree, joints, qd)
    acc: list[Motion] = []
    forces: list[Force] = []
    for i, b in enumerate(tree.bodies):
        ap = acc[b.parent] if b.parent >= 0 else base_acceleration(gravity)
        a = add_S(b, motion_to_child(b, joints[i], ap), row(qdd, i))
        a = s.fence(motion_add(a, cross_S(b, vel[i], row(qd, i))))
        acc.append(a)
        Y = rigid(b)
        forces.append(s.fence(force_add(rigid_times(Y, a), cross_force(vel[i], rigid_times(Y, vel[i])))))
    tau: list[Scalar] = [0.0] * tree.n
    for i in range(tree.n - 1, -1, -1):
        b = tree.bodies[i]
        tau[i] = S_dot(b, forces[i])
        if b.parent >= 0:
            forces[b.parent] = s.fence(force_add(forces[b.parent], force_to_parent(b, joints[i], forces[i])))
    return tau


def crba(tree: Tree, q, joints=None) -> dict[tuple[int, int], Scalar]:
    """M(q) by composite inertias: {(i, j): M_ij} for j an ancestor of i or i itself
    (the other entries of the lower triangle are zero)."""
    joints = joint_states(tree, q) if joints is None else joints
    Yc = [rigid(b) for b in tree.bodies]
    for i in range(tree.n - 1, -1, -1):
        b = tree.bodies[i]
        if b.parent >= 0:
            Yc[b.parent] = s.fence(rigid_add(Yc[b.parent], rigid_to_parent(b, joints[i], Yc[i])))
    M: dict[tuple[int, int], Scalar] = {}
    for i, b in enumerate(tree.bodies):
        F = rigid_times(Yc[i], add_S(b, ZERO_MOTION, 1.0))
        M[i, i] = S_dot(b, F)
        k = i
        while tree.bodies[k].parent >= 0:
            F = force_to_parent(tree.bodies[k], joints[k], F)
            k = tree.bodies[k].parent
            M[i, k] = S_dot(tree.bodies[k], F)
    return M


def aba(tree: Tree, q, qd, tau, gravity: Vec3, joints=None) -> list[Scalar]:
    """q̈ by the articulated-body algorithm (three passes, Featherstone Table 7.1)."""
    joints = joint_states(tree, q) if joints is None else joints
    n = tree.n
    vel = velocities(tree, joints, qd)
    c = [cross_S(b, vel[i], row(qd, i)) for i, b in enumerate(tree.bodies)]
    IA = [artic_of(b) for b in tree.bodies]
    pA = [cross_force(vel[i], rigid_times(rigid(b), vel[i])) for i, b in enumerate(tree.bodies)]
    U: list[Force] = [ZERO_FORCE] * n
    Dinv: list[Scalar] = [0.0] * n
    u: list[Scalar] = [0.0] * n
    for i in range(n - 1, -1, -1):
        b = tree.bodies[i]
        U[i] = artic_column(b, IA[i])
        Dinv[i] = s.div(1.0, S_dot(b, U[i]))
        u[i] = s.sub(row(tau, i), S_dot(b, pA[i]))
        U[i], Dinv[i], u[i] = s.fence((U[i], Dinv[i], u[i]))
        if b.parent >= 0:
            W = Force(s.scale3(Dinv[i], U[i].n), s.scale3(Dinv[i], U[i].f))
            Ia = artic_minus_outer(IA[i], U[i], W)
            pa = force_add(force_add(pA[i], artic_times(Ia, c[i])),
                           Force(s.scale3(u[i], W.n), s.scale3(u[i], W.f)))
            p = b.parent
            IA[p], pA[p] = s.fence((artic_add(IA[p], artic_to_parent(b, joints[i], Ia)),
                                    force_add(pA[p], force_to_parent(b, joints[i], pa))))
    qdd: list[Scalar] = [0.0] * n
    acc: list[Motion] = []
    for i, b in enumerate(tree.bodies):
        ap = acc[b.parent] if b.parent >= 0 else base_acceleration(gravity)
        a = motion_add(motion_to_child(b, joints[i], ap), c[i])
        qdd[i] = s.mul(s.sub(u[i], force_dot(U[i], a)), Dinv[i])
        acc.append(s.fence(add_S(b, a, qdd[i])))
    return qdd


def ltdl(tree: Tree, M: dict[tuple[int, int], Scalar]):
    """M = Lᵀ D L with L unit lower triangular of the tree's sparsity (Featherstone Table 6.3).
    Returns (L, Dinv): L[(k, i)] for i a strict ancestor of k, Dinv[k] = 1 / D_k."""
    H = dict(M)
    Dinv: list[Scalar] = [0.0] * tree.n
    for k in range(tree.n - 1, -1, -1):
        Dinv[k] = s.div(1.0, H[k, k])
        for i in tree.ancestors(k):
            a = s.mul(H[k, i], Dinv[k])
            for j in [i] + tree.ancestors(i):
                H[i, j] = s.sub(H[i, j], s.mul(a, H[k, j]))
            H[k, i] = a
        H[k, k], Dinv[k] = s.fence((H[k, k], Dinv[k]))
    L = {key: v for key, v in H.items() if key[0] != key[1]}
    return L, Dinv


def ltdl_solve(tree: Tree, L, Dinv, y: list[Scalar]) -> list[Scalar]:
    """M⁻¹ y = L⁻¹ D⁻¹ L⁻ᵀ y (Featherstone Table 6.4)."""
    y = list(y)
    for i in range(tree.n - 1, -1, -1):
        for j in tree.ancestors(i):
            y[j] = s.sub(y[j], s.mul(L[i, j], y[i]))
    y = [s.mul(x, d) for x, d in zip(y, Dinv)]
    for i in range(tree.n):
        for j in tree.ancestors(i):
            y[i] = s.sub(y[i], s.mul(L[i, j], y[j]))
    return y


def full_symmetric(tree: Tree, M: dict[tuple[int, int], Scalar]) -> list[list[Scalar]]:
    """The dense n×n matrix of a `crba` result."""
    out = [[0.0] * tree.n for _ in range(tree.n)]
    for (i, j), v in M.items():
        out[i][j] = out[j][i] = v
    return out


def frame_kinematics(tree: Tree, q, body: int, rotation: Mat3, translation: Vec3):
    """World pose (R (3 × 3), p) and body Jacobian (6 × n: (Rᵀω, Rᵀṗ) = J q̇, ω and the
    origin's velocity ṗ in world axes) of a frame fixed on ``body``, placed by
    (``rotation``, ``translation``) in that body's computation frame. Per body along the
    way: Rᵢ = R_parent R'ᵢ Rz(qᵢ), pᵢ = p_parent + R_parent p'ᵢ (+ Rᵢ e_z qᵢ when
    prismatic); a joint's column is (a, a × (p − pᵢ)) for a rotation about the world axis
    a = Rᵢ e_z, (0, a) for a slide along it."""
    joints = joint_states(tree, q)
    chain = tree.ancestors(body)[::-1] + [body]
    eye = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    R: dict[int, Mat3] = {}
    p: dict[int, Vec3] = {}
    for i in chain:
        b, j = tree.bodies[i], joints[i]
        Rp, pp = (R[b.parent], p[b.parent]) if b.parent >= 0 else (eye, s.ZERO3)
        Ri = matmul3(Rp, b.R)
        p[i] = s.add3(pp, s.matvec(Rp, b.p))
        if b.kind == ROTATIONAL:
            Ri = matmul3(Ri, rotz_matrix(j.c, j.sn))
        else:
            p[i] = s.add3(p[i], s.scale3(j.d, (Ri[0][2], Ri[1][2], Ri[2][2])))
        R[i] = Ri
    Rf = matmul3(R[body], rotation)
    pf = s.add3(p[body], s.matvec(R[body], translation))
    columns = []
    for i in range(tree.n):
        if i not in R:
            columns.append((0.0,) * 6)
            continue
        a = (R[i][0][2], R[i][1][2], R[i][2][2])
        w, v = (a, s.cross(a, s.sub3(pf, p[i]))) if tree.bodies[i].kind == ROTATIONAL else (
            s.ZERO3, a)
        columns.append(s.matTvec(Rf, w) + s.matTvec(Rf, v))
    return Rf, pf, [[columns[i][r] for i in range(tree.n)] for r in range(6)]
