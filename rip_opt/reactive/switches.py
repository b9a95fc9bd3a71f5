"""Implicit functions and switches of the purging maps, with gradients and Hessians.

Every function returns a :class:`Jet` ``(f, fx, fy, fxx, fxy, fyy)``: the value, the gradient and
the three entries of the symmetric Hessian, as plain floats (one point per call: this sits in the
control loop, where small numpy arrays cost more than float arithmetic).

- R-function conjunction (Rvachev), for any ``p >= 1``:
  ``a ∧ b = a + b − (|a|ᵖ + |b|ᵖ)^(1/p)``, positive iff both are, zero exactly on the boundary.
  Folding it over the half-planes ``nᵢ·(x − aᵢ)`` (inward normals) of a convex polygon gives an
  implicit function positive inside and zero exactly on the boundary.
- ``β`` = minus the conjunction over the piece's half-planes (negative inside, zero on the boundary);
  ``σ_β = exp(−μ1/(ε − β)) / exp(−μ1/ε)`` for ``β < ε``, else 0.
- ``γ`` = the conjunction over the collar's half-planes (positive inside the collar);
  ``α = γ/‖x − c‖``, ``σ_γ = exp(−μ2/α)`` for ``γ > 0``, else 0.
- ``σ = σ_γ σ_β / (σ_γ σ_β + 1 − σ_β)``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rip_opt.reactive.kernels import KERNELS


class Jet(NamedTuple):
    """Value, gradient and Hessian entries of a scalar function of the plane."""

    f: float
    fx: float
    fy: float
    fxx: float
    fxy: float
    fyy: float


ZERO = Jet(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def r_conjunction_polygon(x: float, y: float, points: np.ndarray, normals: np.ndarray, p: float) -> Jet:
    """Fold of ``a ∧ b`` over the half-planes ``nᵢ·(x − aᵢ)``; ``normals`` point inward.  Where the compiled
    loops are built (:mod:`rip_opt.reactive.kernels`) the fold runs there, with the same floats."""
    if KERNELS is not None and points.flags.c_contiguous and normals.flags.c_contiguous and len(points):
        return Jet(*KERNELS.r_conjunction_polygon(float(x), float(y), points, normals, float(p)))
    vals = ((x - points[:, 0]) * normals[:, 0] + (y - points[:, 1]) * normals[:, 1]).tolist()
    nx = normals[:, 0].tolist()
    ny = normals[:, 1].tolist()
    f = vals[0]
    fx = nx[0]
    fy = ny[0]
    fxx = fxy = fyy = 0.0
    pm1 = p - 1.0
    for k in range(1, len(vals)):
        b = vals[k]
        bx = nx[k]
        by = ny[k]
        a = f
        aa = abs(a)
        ab = abs(b)
        big = aa if aa > ab else ab
        if big == 0.0:
            # both zero: a vertex of the polygon; the conjunction is 0 with a bounded gradient
            f = 0.0
            fx = 0.5 * (fx + bx)
            fy = 0.5 * (fy + by)
            continue
        ra = aa / big
        rb = ab / big
        norm = big * (ra**p + rb**p) ** (1.0 / p)
        ta = aa / norm
        tb = ab / norm
        sa = 1.0 if a >= 0 else -1.0
        sb = 1.0 if b >= 0 else -1.0
        ta1 = ta**pm1
        tb1 = tb**pm1
        wa = 1.0 - sa * ta1
        wb = 1.0 - sb * tb1
        # second derivatives of -N(a, b), N = (|a|^p + |b|^p)^(1/p)
        caa = -pm1 / norm * (ta1 / ta - ta1 * ta1) if ta > 0 else 0.0
        cbb = -pm1 / norm * (tb1 / tb - tb1 * tb1) if tb > 0 else 0.0
        cab = pm1 / norm * sa * sb * ta1 * tb1
        gxx = wa * fxx + caa * fx * fx + cab * 2.0 * fx * bx + cbb * bx * bx
        gxy = wa * fxy + caa * fx * fy + cab * (fx * by + fy * bx) + cbb * bx * by
        gyy = wa * fyy + caa * fy * fy + cab * 2.0 * fy * by + cbb * by * by
        f = a + b - norm
        fx, fy = wa * fx + wb * bx, wa * fy + wb * by
        fxx, fxy, fyy = gxx, gxy, gyy
    return Jet(f, fx, fy, fxx, fxy, fyy)


def sigma_beta(beta: Jet, epsilon: float, mu_1: float) -> Jet:
    """``σ_β = exp(−μ1/(ε − β) + μ1/ε)`` for ``β < ε``, else 0."""
    b = beta.f
    if b >= epsilon:
        return ZERO
    e = epsilon - b
    s = math.exp(-mu_1 / e + mu_1 / epsilon)
    d1 = -mu_1 * s / (e * e)
    d2 = s * (mu_1 * mu_1 / e**4 - 2.0 * mu_1 / e**3)
    return _compose(s, d1, d2, beta)


def _compose(s: float, d1: float, d2: float, g: Jet) -> Jet:
    """Jet of ``φ(g(x))`` from ``φ, φ', φ''`` at ``g(x)``."""
    return Jet(
        s,
        d1 * g.fx,
        d1 * g.fy,
        d2 * g.fx * g.fx + d1 * g.fxx,
        d2 * g.fx * g.fy + d1 * g.fxy,
        d2 * g.fy * g.fy + d1 * g.fyy,
    )


def sigma_gamma(gamma: Jet, x: float, y: float, cx: float, cy: float, mu_2: float) -> Jet:
    """``σ_γ = exp(−μ2 ‖x − c‖/γ)`` for ``γ > 0``, else 0."""
    g = gamma.f
    if g <= 0.0:
        return ZERO
    wx = x - cx
    wy = y - cy
    d = math.hypot(wx, wy)
    if d == 0.0:
        return ZERO
    ux = wx / d
    uy = wy / d
    # d's derivatives
    dxx = (1.0 - ux * ux) / d
    dxy = -ux * uy / d
    dyy = (1.0 - uy * uy) / d
    # alpha = g / d
    al = g / d
    ax = gamma.fx / d - g * ux / (d * d)
    ay = gamma.fy / d - g * uy / (d * d)
    d2 = d * d
    d3 = d2 * d
    axx = gamma.fxx / d - 2.0 * gamma.fx * ux / d2 - g * dxx / d2 + 2.0 * g * ux * ux / d3
    axy = gamma.fxy / d - (gamma.fx * uy + gamma.fy * ux) / d2 - g * dxy / d2 + 2.0 * g * ux * uy / d3
    ayy = gamma.fyy / d - 2.0 * gamma.fy * uy / d2 - g * dyy / d2 + 2.0 * g * uy * uy / d3
    s = math.exp(-mu_2 / al)
    if s == 0.0:
        return ZERO
    d1 = mu_2 * s / (al * al)
    dd = s * (mu_2 * mu_2 / al**4 - 2.0 * mu_2 / al**3)
    return _compose(s, d1, dd, Jet(al, ax, ay, axx, axy, ayy))


def blend(sb: Jet, sg: Jet) -> Jet:
    """``σ = σ_γ σ_β / (σ_γ σ_β + 1 − σ_β)`` with its gradient and Hessian."""
    if sb.f == 0.0 or sg.f == 0.0:
        return ZERO
    # A = sg*sb, D = A + 1 - sb
    A = sg.f * sb.f
    Ax = sg.fx * sb.f + sg.f * sb.fx
    Ay = sg.fy * sb.f + sg.f * sb.fy
    Axx = sg.fxx * sb.f + 2.0 * sg.fx * sb.fx + sg.f * sb.fxx
    Axy = sg.fxy * sb.f + sg.fx * sb.fy + sg.fy * sb.fx + sg.f * sb.fxy
    Ayy = sg.fyy * sb.f + 2.0 * sg.fy * sb.fy + sg.f * sb.fyy
    D = A + 1.0 - sb.f
    if D <= 0.0:
        return Jet(1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    Dx = Ax - sb.fx
    Dy = Ay - sb.fy
    Dxx = Axx - sb.fxx
    Dxy = Axy - sb.fxy
    Dyy = Ayy - sb.fyy
    s = A / D
    # s = A/D: s' = (A' - s D')/D ; s'' = (A'' - s D'' - s'_i D'_j - s'_j D'_i)/D
    sx = (Ax - s * Dx) / D
    sy = (Ay - s * Dy) / D
    sxx = (Axx - s * Dxx - 2.0 * sx * Dx) / D
    sxy = (Axy - s * Dxy - sx * Dy - sy * Dx) / D
    syy = (Ayy - s * Dyy - 2.0 * sy * Dy) / D
    return Jet(s, sx, sy, sxx, sxy, syy)
