"""Differentiable numerical inverse kinematics for kinematic trees (Levenberg–Marquardt).

The residual lives on the group: for a full pose target T* of a frame, r = log(T*⁻¹ T(q))
∈ se(3) (ω, v), weighted by ``orientation_weight`` on ω; for a position target p*,
r = p(q) − p*. ``lietorch_cartan.kinematics.frame_pose`` gives T(q). The solver is
``optimistix.IndirectLevenbergMarquardt`` (Moré's trust-region Levenberg–Marquardt,
Jacobians by autodiff); optimistix's plain ``LevenbergMarquardt``, whose damping follows a
fixed schedule, stalled on ill-conditioned chains (a 6-joint chain with σ_min(J) = 0.017:
no convergence in 200 steps where this one takes 8–18). Its solution
is differentiable with respect to the targets and the model parameters by the implicit
function theorem (optimistix's ``ImplicitAdjoint``) and never raises: the returned
``result`` code and its ``converged`` flag report convergence, and the final residual norm is
returned for the caller to judge (a converged but unreachable target leaves a residual).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np
import optimistix as optx

from lietorch_cartan.groups.se3 import SE3
from lietorch_cartan.kinematics.forward import frame_pose
from lietorch_cartan.models import configuration
from lietorch_cartan.models.model import Model, check_vector


class IKResult(NamedTuple):
    q: jnp.ndarray  # (nq,) solution (inactive joints as in q0)
    residual: jnp.ndarray  # final stacked residual
    result: optx.RESULTS  # the solver's status code
    steps: jnp.ndarray  # iterations taken

    @property
    def converged(self):
        """bool: optimistix reported success (the toolkit's one convention for iterations:
        ``result`` and ``converged``, as the curves' solves)."""
        return self.result == optx.RESULTS.successful


def _residual(model: Model, q, targets, orientation_weight):
    parts = []
    for name, target in targets.items():
        pose = frame_pose(model, q, name)
        if isinstance(target, SE3):
            xi = (target.inverse() @ pose).log()
            parts.append(jnp.concatenate([orientation_weight * xi[:3], xi[3:]]))
        else:
            parts.append(pose.translation - target)
    return jnp.concatenate(parts)


def solve_ik(model: Model, targets: Mapping[str, SE3 | jnp.ndarray], q0,
             active: Sequence[int] | None = None, orientation_weight: float = 1.0,
             max_steps: int = 200, rtol: float = 1e-12, atol: float = 1e-12) -> IKResult:
    """Levenberg–Marquardt IK: joint values reaching ``targets`` (frame name → ``SE3`` pose
    or (3,) position) starting from q0 (nq,); only the joints ``active`` (indices; default
    all) move. Free and spherical joints move in their raw coordinates (the residual reads
    quaternions normalised; the result's are unit). Jittable (model, targets and q0 are
    pytrees; names and indices static)."""
    q0 = check_vector(model, q0, "q0", model.nq)
    if not targets:
        raise ValueError("solve_ik: targets is empty")
    names = set(model.topology.frame_names) | set(model.topology.body_names)
    for name, target in targets.items():
        if name not in names:
            raise ValueError(f"solve_ik: unknown frame {name!r}")
        if not isinstance(target, SE3) and jnp.shape(target) != (3,):
            raise ValueError(f"solve_ik: target of {name!r} must be an SE3 or a (3,) position, "
                             f"got shape {jnp.shape(target)}")
    idx = np.arange(model.nq) if active is None else np.asarray(tuple(active), int)
    if active is not None and any(not 0 <= int(i) < model.nq for i in active):
        raise ValueError(f"solve_ik: active joint indices {tuple(active)} out of range "
                         f"[0, {model.nq})")

    def fn(y, args):
        model_, targets_, q_base = args
        return _residual(model_, q_base.at[idx].set(y), targets_, orientation_weight)

    solver = optx.IndirectLevenbergMarquardt(rtol=rtol, atol=atol)
    sol = optx.least_squares(fn, solver, q0[idx], args=(model, dict(targets), q0),
                             max_steps=max_steps, throw=False)
    q = configuration.normalize(model, q0.at[idx].set(sol.value))  # unit quaternions
    residual = _residual(model, q, targets, orientation_weight)
    return IKResult(q, residual, sol.result, sol.stats["num_steps"])
