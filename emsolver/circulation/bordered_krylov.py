"""GMRES on the bordered Newton system, preconditioned by the factors of an older tangent.

The volume-constrained Newton (constrained.py) solves, per iteration, for the displacement
update y and the pressure update q

    [ K    -G ] [y]   [R]        K = dR/du, G = dR/dp (the follower-pressure load at unit
    [ g^T  V' ] [q] = [c]        pressure), g = dV/du, V' = dV_0D/dp, c = V - V_0D.

With a kept K_0 (factorised earlier) in place of K this is the chord iteration, which converges
linearly and slowly once the tangent has moved (the isovolumic contraction: the active tension
stiffens the fibres within a few ms). Refactorising K costs tens of back-substitutions on the
P2 LV. Instead, GMRES (right-preconditioned, so it minimises the true residual) solves the
system with the freshly assembled K, preconditioned by the exact inverse of the bordered matrix
with K_0 and b_0 = K_0^-1 G_0 (one back-substitution per application):

    a = K_0^-1 r,   q = (r_c - g.a) / (g.b_0 + V'),   y = a + b_0 q.

This is Newton-Krylov with a lagged preconditioner (Knoll & Keyes 2004, J Comput Phys 193:357,
section 3.1): the outer iteration is Newton's (fast near the solution), one GMRES iteration
costs a back-substitution and a product with K, and the factors are renewed only when GMRES
needs more than `max_it` iterations. The augmented vectors hold the owned displacement entries
of each rank and, on the last rank, the pressure update.
"""
from __future__ import annotations

import numpy as np
from petsc4py import PETSc

__all__ = ["BorderedKrylov"]


class BorderedKrylov:
    """solve(action, R, c, g, dV_dp, factors, b_0) -> (converged, y, q, iterations).
    action(y, q, out) sets out = K y - G q at the current iterate and g is dV/du there;
    factors (a KSP) hold K_0 and b_0 = K_0^-1 G_0 was kept with them. y is a vector of the
    unknown's layout (`like`), q a float. rtol: GMRES's relative tolerance (the forcing term
    of the inexact Newton); max_it: its iteration limit, also its restart length."""

    def __init__(self, like: PETSc.Vec, rtol: float = 0.1, max_it: int = 20):
        if not 0 < rtol < 1:
            raise ValueError(f"BorderedKrylov: rtol must lie in (0, 1), got {rtol}")
        if not (isinstance(max_it, int) and max_it >= 1):
            raise ValueError(f"BorderedKrylov: max_it must be an integer >= 1, got {max_it!r}")
        comm = like.getComm()
        self._mpi = comm.tompi4py()
        self._last = self._mpi.size - 1                   # the rank that holds q
        self._n = like.getLocalSize()
        n_aug = self._n + (1 if self._mpi.rank == self._last else 0)
        N = like.getSize() + 1
        self._y, self._t, self._a = (like.duplicate() for _ in range(3))
        self.y = like.duplicate()
        # this object is the python context of both: mult() is the operator, apply() the PC
        self._op = PETSc.Mat().createPython(((n_aug, N), (n_aug, N)), self, comm)
        self._op.setUp()
        self._rhs, self._z = self._op.createVecs()
        self.ksp = PETSc.KSP().create(comm)
        self.ksp.setType("gmres")
        self.ksp.setGMRESRestart(max_it)
        self.ksp.setOperators(self._op)
        pc = self.ksp.getPC()
        pc.setType("python")
        pc.setPythonContext(self)
        self.ksp.setPCSide(PETSc.PC.Side.RIGHT)
        self.ksp.setNormType(PETSc.KSP.NormType.UNPRECONDITIONED)
        self.ksp.setTolerances(rtol=rtol, atol=0.0, max_it=max_it)
        self.ksp.setInitialGuessNonzero(False)
        self.rtol, self.max_it = rtol, max_it

    def solve(self, action, R, c, g, dV_dp, factors, b_0):
        self.action, self.g, self.dV, self.factors, self.b = action, g, dV_dp, factors, b_0
        self.gb = g.dot(b_0) + dV_dp
        self._pack(R, c, self._rhs)
        self._z.set(0.0)
        self.ksp.solve(self._rhs, self._z)
        q = self._unpack(self._z, self.y)
        converged = self.ksp.getConvergedReason() > 0
        return converged, self.y, q, self.ksp.getIterationNumber()

    # ------------------------------------------------------- augmented <-> unknown layout
    def _pack(self, vec, scalar, aug):
        out = aug.getArray()
        out[:self._n] = vec.getArray(readonly=True)
        if self._mpi.rank == self._last:
            out[self._n] = scalar

    def _unpack(self, aug, vec) -> float:
        arr = aug.getArray(readonly=True)
        vec.getArray()[:] = arr[:self._n]
        return self._mpi.bcast(float(arr[self._n]) if self._mpi.rank == self._last else None,
                               root=self._last)

    # ------------------------------------------------------- PETSc python-context methods
    def mult(self, mat, z, w):
        """w = [[K, -G], [g^T, V']] z."""
        q = self._unpack(z, self._y)
        self.action(self._y, q, self._t)
        self._pack(self._t, self.g.dot(self._y) + self.dV * q, w)

    def apply(self, pc, r, z):
        """z = the exact inverse of [[K_0, -G_0], [g^T, V']] applied to r."""
        r_c = self._unpack(r, self._y)
        self.factors.solve(self._y, self._a)
        q = (r_c - self.g.dot(self._a)) / self.gb
        if not np.isfinite(q):
            q = 0.0
        self._a.axpy(q, self.b)
        self._pack(self._a, q, z)
