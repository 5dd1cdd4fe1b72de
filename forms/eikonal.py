"""UFL forms of the anisotropic eikonal equation for activation times (the "eikonal" of the
reaction-eikonal model, Neic et al. 2017, J Comput Phys 346:191, eq. 1), with a vanishing
viscosity that makes its Galerkin P1 discretisation stable and Newton-solvable.

The activation time T [ms] solves

    sqrt(grad T . V grad T) = 1   in the tissue,   T = T0 at the sources,
    V = c_f^2 f f^T / (f . f) + c_t^2 (I - f f^T / (f . f))   [cm^2/ms^2],

the speed c_f along the fibre f and c_t across it [cm/ms]. We solve its viscous form
(the eikonal-diffusion equation of Colli Franzone & Guerri 1993, Math Biosci 113:145, with its
curvature coefficient replaced by an artificial one that vanishes with the mesh)

    sqrt(grad T . V grad T + delta) - div(eps V grad T) = 1,   n . V grad T = 0 on the boundary,

eps = s alpha h / c_max [ms] per cell (h the cell diameter, c_max = max(c_f, c_t)): the element
Peclet number of the first-order term (speed ~c, diffusion eps c^2) is 1 / (2 s alpha), so the
discrete problem is stable for alpha ~ 1 and the solution tends to the viscosity solution of the
eikonal (the first arrival) as h -> 0, at first order in h (the viscosity slows a front of
curvature kappa by eps c^2 kappa, the Colli Franzone-Guerri curvature effect). A continuation
in s (from large to 1) carries Newton from the linear problem to the final viscosity.
delta (dimensionless, tiny) keeps the square root differentiable where grad T = 0 (at the
start of Newton): from T = 0 the first Newton step solves -div(eps V grad T) = 1.

The weak form: R(T; phi) = int (sqrt(grad T . V grad T + delta) - 1) phi
                           + eps V grad T . grad phi dx.
Units: ms, cm, cm/ms.
"""
from __future__ import annotations

import ufl


def speed_tensor(c_f, c_t, f):
    """V = c_f^2 f f^T/|f|^2 + c_t^2 (I - f f^T/|f|^2) [cm^2/ms^2]; f need not be unit."""
    d = ufl.shape(f)[0]
    ff = ufl.outer(f, f) / ufl.dot(f, f)
    return c_t ** 2 * ufl.Identity(d) + (c_f ** 2 - c_t ** 2) * ff


def viscosity(mesh, scale, c_max):
    """eps = scale h / c_max [ms] per cell: scale = s alpha (the continuation's current level)."""
    return scale * ufl.CellDiameter(mesh) / c_max


def eikonal_residual(T, phi, V, eps, *, delta=1e-10, quadrature_degree=2):
    """R(T; phi) of the viscous eikonal (module docstring). T: the P1 activation time [ms];
    V: speed_tensor(...); eps: viscosity(...) [ms]. The degree is fixed: UFL's estimate for the
    square root is far above what P1 gradients (constant per cell) need."""
    mesh = ufl.domain.extract_unique_domain(phi)
    dx = ufl.Measure("dx", domain=mesh, metadata={"quadrature_degree": quadrature_degree})
    g = ufl.grad(T)
    return ((ufl.sqrt(ufl.dot(g, V * g) + delta) - 1.0) * phi
            + eps * ufl.dot(V * g, ufl.grad(phi))) * dx
