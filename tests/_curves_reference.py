"""Independent reference for the curve tests: the stationary-acceleration ODE in 4×4 matrices
(Ġ = V^ G, V̈ = Ad(G) X, eq. 59) integrated by scipy's DOP853 — no JAX, no group classes."""

import numpy as np
import scipy.integrate


def hat3(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def adjoint(G):
    R, p = G[:3, :3], G[:3, 3]
    return np.block([[R, np.zeros((3, 3))], [hat3(p) @ R, R]])


def stationary_curve(G0, V0, dV0, X, ts):
    """(G (T,4,4), V (T,6), dV (T,6)) at ``ts`` (increasing, ts[0] = 0) from G(0) = G0."""
    X = np.asarray(X, float)

    def rhs(t, y):
        G = y[:16].reshape(4, 4)
        V, dV = y[16:22], y[22:]
        S = np.zeros((4, 4))
        S[:3, :3], S[:3, 3] = hat3(V[:3]), V[3:]
        return np.concatenate([(S @ G).ravel(), dV, adjoint(G) @ X])

    y0 = np.concatenate([np.asarray(G0, float).ravel(), np.asarray(V0, float),
                         np.asarray(dV0, float)])
    ts = np.asarray(ts, float)
    sol = scipy.integrate.solve_ivp(rhs, (ts[0], ts[-1]), y0, method="DOP853", rtol=1e-13,
                                    atol=1e-13, t_eval=ts)
    y = sol.y.T
    return y[:, :16].reshape(-1, 4, 4), y[:, 16:22], y[:, 22:]
