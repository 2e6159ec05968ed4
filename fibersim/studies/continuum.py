"""The continuum reference for buckling: an inextensible elastic rod in a linear flow.

Written independently of the bead model (numpy and scipy; of ``fibersim`` only the
slender-body log ``c(eps)``, ``fibersim.model.elastoviscous``, the one place of the
``mu_bar`` formula), so that the chain's thresholds (``fibersim.studies.buckling``) can be compared
with a continuous rod. docs/VALIDATION.md, "The continuum limit", has the comparison;
``benchmarks/continuum_limit.py`` prints it.

The rod
-------
Length ``L``, bending modulus ``B``, free ends, centre line ``x(s, t)``,
``s in [-L/2, L/2]``, inextensible (``|x_s| = 1``), tension ``T(s)`` the Lagrange multiplier,
in a linear flow ``U(x) = gammadot G x``. The elastic force per length on the rod,
``f = (T x_s)_s - B x_ssss``, is the force the rod exerts on the fluid. Two drag laws:

* **local drag** (resistive force theory):
  ``x_t = U + [ (I - x_s x_s)/zeta_perp + x_s x_s/zeta_par ] f``. ``drag_ratio`` is
  ``r = zeta_par/zeta_perp``: 1 is the isotropic drag of a free-draining bead chain, 1/2 the
  slender body's leading order (below).
* **nonlocal slender-body theory** (Keller & Rubinow, J. Fluid Mech. 75, 705, 1976; in the
  form of Tornberg & Shelley, J. Comput. Phys. 196, 8, 2004, for a rod of spheroidal radius
  profile with maximum radius ``eps L``):
  ``8 pi eta (x_t - U) = [c (I + x_s x_s) + 2 (I - x_s x_s)] f + K[f]``,
  ``K[f](s) = int [ (I + R R^T/|R|^2)/|R| f(s') - (I + x_s x_s)/|s - s'| f(s) ] ds'``,
  ``R = x(s) - x(s')``, ``c = -ln(eps^2 e)``. Its leading order in ``1/c`` is the local
  drag with ``zeta_perp = 8 pi eta / c`` and ``zeta_par = zeta_perp / 2`` (ratio 1/2).

**The elasto-viscous number.** ``mu_bar = 8 pi eta gammadot L^4 / (B c)``,
``c = -ln(eps^2 e)`` (Becker & Shelley 2001, Tornberg & Shelley 2004, Liu et al. 2018): for
the local slender-body rod ``mu_bar = zeta_perp gammadot L^4 / B`` exactly, so every local
threshold here is given as ``zeta gammadot L^4 / B`` with ``zeta = zeta_perp`` (for isotropic
drag, the drag per length). ``eps`` is whatever the caller calls the slenderness; the
comparison with the bead chain uses ``eps = d/L`` (``elastoviscous_log``).

The straight rod along the compressional axis
---------------------------------------------
A straight rod ``x = s p`` with ``p`` an eigenvector of the strain rate ``E`` (eigenvalue
``-kappa gammadot``, ``kappa > 0``: compression) is held still by its tension. Axially,
``T_s`` balances the axial drag of the flow ``U.p = -kappa gammadot s``:

* local: ``T = zeta_par kappa gammadot (s^2 - L^2/4) / 2`` (``T = 0`` at the free ends);
* nonlocal: ``8 pi eta kappa gammadot s = 2 (c + K_s) T_s``, with the scalar finite-part
  operator ``K_s[phi](s) = int (phi(s') - phi(s))/|s - s'| ds'``, for which the Legendre
  polynomials are eigenfunctions (``K_s P_n = -2 H_n P_n``, ``H_n`` the harmonic number;
  Götz 2000, used by Tornberg & Shelley): ``T_s`` is linear,
  ``T = 8 pi eta kappa gammadot (s^2 - L^2/4) / (4 (c - 2))``, the local tension with
  ``c`` replaced by ``c - 2`` (so ``eps < exp(-3/2) = 0.22`` is required).

A transverse displacement ``h(s) n``, ``n`` the eigenvector of ``E`` with eigenvalue
``g gammadot`` (the transverse stretching), obeys at linear order

* local: ``h_t = g gammadot h + [ (T h_s)_s + (1/r - 1) T_s h_s - B h_ssss ] / zeta_perp``.
  The middle term is the axial drag resolved on the tilted tangent: the fluid slides along
  the rod, and with ``r != 1`` the tilt turns part of that axial drag into a normal
  velocity. Without it (``tension_coupling=False``) the slender-body rod would be the
  isotropic rod with the tension halved.
* nonlocal: ``8 pi eta (h_t - g gammadot h) = (c + 2 + K_s)[f_n] + (c - 2) T_s h_s + J[h]``,
  ``f_n = (T h_s)_s - B h_ssss`` and
  ``J[h](s) = int [ T_s(s') (h(s) - h(s'))/(s - s') - T_s(s) h_s(s) ] / |s - s'| ds'`` (the
  tilt of the nonlocal ``R R^T`` acting on the base force).

Free ends: ``h_ss = h_sss = 0``. In ``X = 2 s / L in [-1, 1]`` and time ``1/gammadot`` the
local operator is ``sigma h = g h + (r kappa/2)(X^2 - 1) h_XX + kappa X h_X - (16/mu) h_XXXX``
with ``mu = zeta_perp gammadot L^4 / B``. The straight rod is symmetric under ``s -> -s``,
so even ``h`` (a C, the first buckling mode) and odd ``h`` (an S) separate. The rigid modes
(``h = 1``, translation with rate ``g``; ``h = X``, rotation with rate ``g + kappa``, the
``2 B_J`` of Jeffery's equation with ``B_J = 1``) are exact eigenfunctions of every model
here and carry no bending; at the threshold (``sigma = 0``) they drop out of the eigenvalue
problem below.

**The threshold.** With ``sigma = 0`` the problem is the generalised eigenproblem
``A0 h = b A4 h`` (``A0`` flow and tension, ``A4`` bending, ``b = 16/mu`` local, ``16 B /
(8 pi eta gammadot L^4) = 16/(mu_bar c)`` nonlocal): the first mode to turn unstable as
``mu`` rises is the largest real ``b``. Discretisation: Legendre spectral collocation, ``h``
by its Legendre coefficients of one parity up to ``degree``, the equation at the positive
Gauss-Legendre nodes and the two free-end conditions at ``X = 1`` (the other end follows by
parity). The operators are exact on polynomials: derivatives and ``K_s`` in coefficient
space, ``J`` by a Gauss rule on a smooth integrand (``_nonlocal_tilt``). Thresholds converge
to ~1e-10 by degree 20.

**Frozen flows.** Shear is not a fixed point (the rod rotates); "frozen at 45 deg" takes the
straight rod on the compressional axis of ``E`` at that instant and drops the rigid rotation
``W``: shear is extension at rate 1/2 (``g = kappa = 1/2``), so its threshold is exactly twice
the planar one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import legendre as leg
from scipy.linalg import eig

from fibersim.model.elastoviscous import slenderness_log

FLOW_GRADIENTS: dict[str, np.ndarray] = {
    "planar-extension": np.diag([1.0, -1.0, 0.0]),
    "uniaxial-extension": np.diag([1.0, -0.5, -0.5]),
    "biaxial-extension": np.diag([0.5, -1.0, 0.5]),
    "shear": np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]),
}
"""Velocity gradients per unit rate ``gammadot`` (``U_i = G_ij x_j``). Planar and uniaxial
as in ``fibersim.params``; biaxial compresses Y at rate 1 and stretches X and Z at 1/2;
shear has ``dU_x/dy = 1``."""

MODELS = ("isotropic", "slender-body", "nonlocal")
"""``isotropic``: local drag, ratio 1; ``slender-body``: local drag, ratio 1/2 (the
leading order of slender-body theory); ``nonlocal``: Keller-Rubinow at finite ``eps``."""

PARITIES = ("even", "odd")
DEFAULT_DEGREE = 24


def elastoviscous_log(eps: float) -> float:
    """``c = -ln(eps^2 e)`` of slender-body theory; ``eps`` the slenderness (radius over
    length for the spheroid of Tornberg & Shelley; the chain comparison uses ``d/L``)."""
    return slenderness_log(eps)


def _check_parity(parity: str) -> int:
    if parity not in PARITIES:
        raise ValueError(f"parity must be one of {PARITIES}, got {parity!r}")
    return PARITIES.index(parity)


def _check_degree(degree: int, parity: int) -> int:
    if not (isinstance(degree, int | np.integer) and 8 <= degree <= 120):
        raise ValueError(f"degree must be an integer in [8, 120], got {degree!r}")
    return int(degree) - (int(degree) - parity) % 2  # the top degree of this parity


@dataclass(frozen=True)
class _Basis:
    """Legendre coefficients of one parity, the collocation nodes and the end ``X = 1``."""

    coeffs: np.ndarray  # (degree+1, m): column j is the coefficient vector of basis j
    nodes: np.ndarray  # (m - 2,) positive Gauss-Legendre nodes

    def deriv(self, c: np.ndarray, k: int) -> np.ndarray:
        out = np.zeros_like(c)
        for j in range(c.shape[1]):
            d = leg.legder(c[:, j], k)
            out[: len(d), j] = d
        return out

    def at(self, x: np.ndarray | float, c: np.ndarray) -> np.ndarray:
        return leg.legvander(np.atleast_1d(x), c.shape[0] - 1) @ c


def _basis(degree: int, parity: int) -> _Basis:
    top = _check_degree(degree, parity)
    ks = np.arange(parity, top + 1, 2)
    m = len(ks)
    coeffs = np.zeros((top + 1, m))
    coeffs[ks, np.arange(m)] = 1.0
    x = leg.leggauss(2 * (m - 2))[0]
    return _Basis(coeffs, np.sort(x[x > 0.0]))


def _harmonic(n: np.ndarray) -> np.ndarray:
    return np.array([sum(1.0 / k for k in range(1, int(j) + 1)) for j in n])


def finite_part(c: np.ndarray) -> np.ndarray:
    """``K_s`` on Legendre coefficients (rows): ``K_s P_n = -2 H_n P_n`` on [-1, 1]."""
    c = np.asarray(c, dtype=float)
    return (
        (-2.0 * _harmonic(np.arange(c.shape[0])))[:, None] * c
        if c.ndim == 2
        else -2.0 * _harmonic(np.arange(c.size)) * c
    )


def nonlocal_degree_limit(eps: float | None) -> int:
    """The highest Legendre degree on which the Keller-Rubinow mobility ``c + 2 + K_s`` is
    positive (``c + 2 > 2 H_n``).

    Above it the operator's eigenvalue ``c + 2 - 2 H_n`` turns negative (Götz 2000; Tornberg
    & Shelley 2004 regularise it for their simulations): those modes have wavelengths
    ``~ L/n`` below a few radii, where slender-body theory does not hold, and they are not
    represented. ``eps = 1/18`` (N = 15, ``d/L``) allows degree 16, enough for 1e-8 on the
    C-mode threshold. ValueError if the limit is below 10 (``eps > 0.088``).
    """
    if eps is None:
        raise ValueError("the nonlocal model needs eps (the slenderness)")
    cc = elastoviscous_log(eps)
    n, h = 0, 0.0
    while 2.0 * (h + 1.0 / (n + 1)) < cc + 2.0 and n < 200:
        n += 1
        h += 1.0 / n
    if n < 10:
        raise ValueError(
            f"eps = {eps!r} is too thick for the nonlocal operator: its mobility "
            f"is positive only up to Legendre degree {n} (need >= 10, "
            f"eps <= 0.088)"
        )
    return n


def _nonlocal_tilt(basis: _Basis, x: np.ndarray, quad: int) -> np.ndarray:
    """``J_X[h](x) = int_{-1}^{1} [x' D(x, x') - x h'(x)] / |x - x'| dx'`` for every basis
    function, ``D`` the divided difference ``(h(x) - h(x'))/(x - x')``.

    Split as ``K_s[h](x) + x int_0^1 (1 - w)/w [h'(x + w(1 - x)) + h'(x - w(1 + x))
    - 2 h'(x)] dw`` (Taylor's remainder, then the ``x'`` integral done exactly): the
    ``w`` integrand is a polynomial, so a Gauss rule with ``quad >= degree`` points is exact.
    """
    c1 = basis.deriv(basis.coeffs, 1)
    w, wt = leg.leggauss(quad)
    w, wt = 0.5 * (w + 1.0), 0.5 * wt
    out = basis.at(x, finite_part(basis.coeffs))
    for i, xi in enumerate(x):
        hp = basis.at(np.concatenate([xi + w * (1.0 - xi), xi - w * (1.0 + xi), [xi]]), c1)
        q = len(w)
        bracket = hp[:q] + hp[q : 2 * q] - 2.0 * hp[-1]
        out[i] += xi * (((1.0 - w) / w * wt) @ bracket)
    return out


def _operators(
    model: str,
    stretch: float,
    squeeze: float,
    parity: int,
    degree: int,
    drag_ratio: float | None = None,
    eps: float | None = None,
    tension_coupling: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(E, A0, A4)``: ``sigma E h = (A0 - b A4) h`` on the coefficients of ``h``, with
    the two end rows of ``E`` zero (module docstring)."""
    if not (math.isfinite(stretch) and math.isfinite(squeeze)):
        raise ValueError(f"stretch and squeeze must be finite, got {stretch!r}, {squeeze!r}")
    if model == "nonlocal":
        degree = min(int(degree), nonlocal_degree_limit(eps))
    bas = _basis(degree, parity)
    c = bas.coeffs
    c1, c2, c3, c4 = (bas.deriv(c, k) for k in (1, 2, 3, 4))
    x = bas.nodes
    ev = bas.at(x, c)
    if model in ("isotropic", "slender-body"):
        r = 1.0 if model == "isotropic" else 0.5
        if drag_ratio is not None:
            r = float(drag_ratio)
        if not (0.0 < r <= 10.0):
            raise ValueError(f"drag_ratio must be in (0, 10], got {drag_ratio!r}")
        b = squeeze if tension_coupling else r * squeeze
        a0 = (
            stretch * ev
            + 0.5 * r * squeeze * (x * x - 1.0)[:, None] * bas.at(x, c2)
            + b * x[:, None] * bas.at(x, c1)
        )
        a4 = bas.at(x, c4)
    elif model == "nonlocal":
        if eps is None:
            raise ValueError("the nonlocal model needs eps (the slenderness)")
        cc = elastoviscous_log(eps)
        if cc <= 2.0:
            raise ValueError(
                f"eps must be below exp(-3/2) = 0.223 (c = -ln(eps^2 e) > 2) "
                f"for the nonlocal base tension, got eps = {eps!r}"
            )

        def mobility(coef: np.ndarray) -> np.ndarray:  # (c + 2 + K_s) on coefficients
            return (cc + 2.0) * coef + finite_part(coef)

        # (X^2 - 1) h_X, differentiated: the tension term's shape, in coefficients
        t_shape = np.zeros((c1.shape[0] + 2, c1.shape[1]))
        for j in range(c1.shape[1]):
            v = leg.legsub(leg.legmulx(leg.legmulx(c1[:, j])), c1[:, j])
            t_shape[: len(v), j] = v
        t_shape = bas.deriv(t_shape, 1)
        quad = max(16, c.shape[0] + 4)
        a0 = (
            stretch * ev
            + squeeze / (4.0 * (cc - 2.0)) * bas.at(x, mobility(t_shape))
            + 0.5 * squeeze * x[:, None] * bas.at(x, c1)
            + squeeze / (2.0 * (cc - 2.0)) * _nonlocal_tilt(bas, x, quad)
        )
        a4 = bas.at(x, mobility(c4))
    else:
        raise ValueError(f"model must be one of {MODELS}, got {model!r}")
    ends = np.vstack([bas.at(1.0, c2), bas.at(1.0, c3)])
    e = np.vstack([np.zeros_like(ends), ev])
    return e, np.vstack([ends, a0]), np.vstack([np.zeros_like(ends), a4])


def _scale(model: str, eps: float | None) -> float:
    """``b = 16/(mu scale)``: the bending coefficient in the scaled operator."""
    if model != "nonlocal":
        return 1.0
    if eps is None:
        raise ValueError("the nonlocal model needs eps (the rod's slenderness)")
    return elastoviscous_log(eps)


def threshold(
    stretch: float = 1.0,
    squeeze: float = 1.0,
    model: str = "isotropic",
    parity: str = "even",
    degree: int = DEFAULT_DEGREE,
    eps: float | None = None,
    drag_ratio: float | None = None,
    tension_coupling: bool = True,
) -> float:
    """The smallest ``mu`` at which a mode of ``parity`` stops decaying.

    Parameters
    ----------
    stretch, squeeze : float
        ``g`` (transverse stretching) and ``kappa`` (axial compression) per unit rate.
    model : str
        One of ``MODELS``.
    parity : str
        ``even`` (C mode) or ``odd`` (S mode).
    degree : int
        Highest Legendre degree of ``h`` (8..120).
    eps : float, optional
        Slenderness of the nonlocal model (``c = -ln(eps^2 e)``).
    drag_ratio : float, optional
        ``zeta_par/zeta_perp`` of a local model (default 1 isotropic, 1/2 slender-body).
    tension_coupling : bool
        Keep the local model's ``(1/r - 1) T_s h_s`` term (module docstring).

    Returns
    -------
    float
        Local models: ``zeta_perp gammadot L^4 / B``; nonlocal:
        ``mu_bar = 8 pi eta gammadot L^4 / (B c)``. ``inf`` if no mode of this parity
        becomes unstable.
    """
    p = _check_parity(parity)
    _, a0, a4 = _operators(model, stretch, squeeze, p, degree, drag_ratio, eps, tension_coupling)
    lam = eig(a0, a4, right=False)
    lam = lam[np.isfinite(lam)]
    real = lam[np.abs(lam.imag) <= 1e-9 * np.maximum(1.0, np.abs(lam.real))].real
    real = real[real > 0.0]
    if real.size == 0:
        return math.inf
    return 16.0 / (float(real.max()) * _scale(model, eps))


def growth_rates(
    mu: float,
    stretch: float = 1.0,
    squeeze: float = 1.0,
    model: str = "isotropic",
    parity: str = "even",
    degree: int = DEFAULT_DEGREE,
    eps: float | None = None,
    drag_ratio: float | None = None,
    tension_coupling: bool = True,
) -> np.ndarray:
    """Eigenvalues ``sigma`` [per unit rate] of the frozen linear dynamics at ``mu`` (the
    units of ``threshold``), largest real part first; the rigid mode of ``parity`` (rate
    ``g`` even, ``g + kappa`` odd) is among them."""
    if not (mu > 0 and math.isfinite(mu)):
        raise ValueError(f"mu must be a positive finite number, got {mu!r}")
    p = _check_parity(parity)
    e, a0, a4 = _operators(model, stretch, squeeze, p, degree, drag_ratio, eps, tension_coupling)
    b = 16.0 / (mu * _scale(model, eps))
    sig = eig(a0 - b * a4, e, right=False)
    sig = sig[np.isfinite(sig)]
    return sig[np.argsort(-sig.real)]


def frozen_rates(gradient: np.ndarray) -> tuple[float, list[float]]:
    """``(kappa, [g1, g2])`` of a straight rod on the compressional axis of ``gradient``.

    ``kappa`` is minus the smallest eigenvalue of the strain rate ``E = (G + G^T)/2`` (the
    axial compression), ``g1, g2`` the other two (the transverse stretching along their
    eigenvectors); the rotation ``W`` is dropped (the frozen-flow criterion).
    """
    g = np.asarray(gradient, dtype=float)
    if g.shape != (3, 3) or not np.all(np.isfinite(g)):
        raise ValueError(f"gradient must be a finite 3x3 array, got shape {g.shape}")
    if abs(np.trace(g)) > 1e-9 * max(1.0, float(np.abs(g).max())):
        raise ValueError(f"gradient must be traceless, trace {np.trace(g)!r}")
    vals = np.linalg.eigvalsh(0.5 * (g + g.T))
    if vals[0] >= 0.0:
        raise ValueError("gradient has no compressional axis")
    return float(-vals[0]), [float(vals[1]), float(vals[2])]


def flow_threshold(
    flow: str | np.ndarray,
    model: str = "isotropic",
    parity: str = "even",
    degree: int = DEFAULT_DEGREE,
    eps: float | None = None,
    **kw,
) -> float:
    """``threshold`` of the rod on the compressional axis of ``flow`` (a name of
    ``FLOW_GRADIENTS`` or a 3x3 gradient), the smaller over the two transverse directions."""
    if isinstance(flow, str):
        if flow not in FLOW_GRADIENTS:
            raise ValueError(f"flow must be one of {tuple(FLOW_GRADIENTS)}, got {flow!r}")
        flow = FLOW_GRADIENTS[flow]
    kappa, gs = frozen_rates(flow)
    return min(threshold(g, kappa, model, parity, degree, eps, **kw) for g in gs)


def cox_equivalent_aspect_ratio(aspect_ratio: float) -> float:
    """Cox's equivalent aspect ratio of a slender cylinder of length over diameter ``r``,
    ``r_e = 1.24 r / sqrt(ln r)`` (Cox, J. Fluid Mech. 45, 625, 1971)."""
    if not (aspect_ratio > 1.0 and math.isfinite(aspect_ratio)):
        raise ValueError(f"aspect_ratio must be a finite number > 1, got {aspect_ratio!r}")
    return 1.24 * aspect_ratio / math.sqrt(math.log(aspect_ratio))


def jeffery_period(aspect_ratio: float) -> float:
    """Jeffery's period ``2 pi (r + 1/r)`` [strain] of a body of aspect ratio ``r``."""
    return 2.0 * math.pi * (aspect_ratio + 1.0 / aspect_ratio)
