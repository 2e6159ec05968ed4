"""Buckling of a straight fiber along the compressional axis of an extensional flow
(``fibersim modes --flow planar-extension``, docs/VALIDATION.md "General linear flows").

A straight fiber along Y, centred on the origin, in planar extension ``U = rate (x, -y, 0)``
(or uniaxial, ``U = rate (x, -y/2, -z/2)``) is a fixed point: the flow squeezes it along
its axis and nothing turns it. The compression grows from 0 at the ends to its largest at
the middle; a stiff fiber stays straight, a soft one buckles. Two ways to find the critical
stiffness ``k_b*`` (per unit strain rate; the dynamics depend on ``k_b*/rate`` only):

* **linear**: the Jacobian of the shape dynamics at the straight state. Deformations are
  the joints' relative rotation vectors ``d_j = w_{j+1} - w_j`` (``fibersim.studies.modes``);
  their rate is ``w_{j+1} - w_j`` with ``w`` the beads' angular velocities of the balance,
  differentiated by central differences. The straight state is symmetric under the
  180-degree point symmetry ``S`` (bead ``i <-> N-1-i``, ``r -> -r``, which maps
  ``U(r) -> -U(-r)``, a symmetry of every linear flow), so the even (C-shaped) deformations
  evolve on their own, without the rigid tilt that the compressional axis is also unstable
  to (the tilt is ``S``-invariant and turns the fiber towards X at Jeffery's rate whatever
  its stiffness). The largest real part of the eigenvalues of the even block, ``sigma``
  [per unit time], changes sign at the critical stiffness; ``sigma`` is affine in
  ``k_b*`` at fixed twist ratio, so the crossing is found by bisection to any precision.
* **continuum** (independent of the model's code): the chain as an inextensible elastic
  rod of length ``L = N l`` (``l`` the bead spacing: each bead carries one spacing),
  isotropic drag ``zeta = 3/l`` per length (the beads' ``3`` each), bending stiffness
  ``B = k_b* l`` (a joint's torque ``k_b* theta`` with ``theta = l / radius``). Its
  transverse displacement ``h(s)`` in the XY plane obeys
  ``zeta h_t = zeta g h + (T h')' - B h''''``, ``g = dU_x/dx`` (the transverse stretching),
  with the compression ``T(s) = zeta c (s^2 - L^2/4) / 2`` (``c = -dU_y/dy``, ``T = 0`` at
  the free ends, where also ``h'' = h''' = 0``). The operator is self-adjoint; on the C
  shapes with no translation (``h`` even in ``s``, ``int h = 0``) its largest eigenvalue
  is 0 when ``B = max_h int(zeta g h^2 - T h'^2) / int(h''^2)``, an Euler-buckling
  balance solved by Rayleigh-Ritz on even Legendre polynomials: the critical stiffness
  ``k_b* = B / l``, i.e. buckling when ``zeta c L^4 / B`` exceeds a pure number.
* **numerical**: the full nonlinear model from a straight fiber with a small symmetric
  (C) bend in the XY plane, integrated over a fixed strain: the bend grows or decays; the
  critical stiffness is bisected on the amplitude ratio between two times (after the
  faster modes have died out).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fibersim.model import initial
from fibersim.model.fiber import FiberModel
from fibersim.params import FiberParams, FlowParams, ModelParams
from fibersim.simulate import Stepper
from fibersim.studies.modes import deformed, parity_bases

COMPRESSION_FLOWS = ("planar-extension", "uniaxial-extension")
"""Flows in which the straight compressed fiber is a fixed point (nonlinear runs apply)."""
FROZEN_FLOWS = (*COMPRESSION_FLOWS, "shear")
"""Flows of the frozen-time (linear) criterion: in shear the fiber rotates, and the criterion
takes it on the compressional axis of the strain rate at that instant."""
CSV_COLUMNS = ("beads", "flow", "bending_stiffness", "growth_rate_linear", "growth_rate_numerical")
AXIS = np.array([0.0, 1.0, 0.0])
"""The compressional axis the fiber lies along (Y in both extensional flows)."""
SHEAR_AXIS = np.array([1.0, -1.0, 0.0]) / math.sqrt(2.0)
"""The compressional axis of simple shear ``U = (y, 0, 0)``: ``E`` has eigenvalue -1/2
along ``(1, -1, 0)/sqrt 2`` (45 degrees from the flow, in the shear plane)."""


def _check_kind(kind: str, allowed: tuple[str, ...] = COMPRESSION_FLOWS) -> str:
    if kind not in allowed:
        raise ValueError(f"flow must be one of {allowed} for the buckling analysis, got {kind!r}")
    return kind


def _check_hydrodynamics(hydrodynamics: str) -> str:
    from fibersim.parameters import HYDRODYNAMICS

    if hydrodynamics not in HYDRODYNAMICS:
        raise ValueError(f"hydrodynamics must be one of {HYDRODYNAMICS}, got {hydrodynamics!r}")
    return hydrodynamics


def _model(
    fiber: FiberParams,
    kind: str,
    rate: float = 1.0,
    hydrodynamics: str = "free-draining",
    allowed: tuple[str, ...] = COMPRESSION_FLOWS,
) -> FiberModel:
    return FiberModel(
        ModelParams(
            fiber=fiber,
            flow=FlowParams(kind=_check_kind(kind, allowed), shear_rate=rate),
            hydrodynamics=_check_hydrodynamics(hydrodynamics),
        )
    )


def compressional_axis(kind: str) -> np.ndarray:
    """The axis the straight fiber lies along: Y in extension, ``SHEAR_AXIS`` in shear."""
    return SHEAR_AXIS if _check_kind(kind, FROZEN_FLOWS) == "shear" else AXIS


def compressed_state(fiber: FiberParams, kind: str = "planar-extension") -> np.ndarray:
    """The straight fiber along the compressional axis of ``kind``, centred on the origin."""
    return initial.straight(fiber, compressional_axis(kind))


def even_shape_jacobian(
    fiber: FiberParams,
    kind: str = "planar-extension",
    epsilon: float = 1e-6,
    hydrodynamics: str = "free-draining",
) -> np.ndarray:
    """``d(d_dot)/d(d)`` on the even (C) deformations at the straight compressed state.

    In shear the fiber lies on the compressional axis at that instant; the flow's rotation
    turns every shape rigidly (free-draining or RPY), so it adds nothing to the joints'
    relative rates and the block is the strain rate's alone (the frozen-flow criterion:
    shear is extension at rate 1/2 plus a rotation).

    Returns the (K, K) block on ``parity_bases(N)[0]`` [per unit time, unit rate].
    """
    if not (epsilon > 0 and math.isfinite(epsilon)):
        raise ValueError(f"epsilon must be a positive finite number, got {epsilon!r}")
    model = _model(fiber, kind, hydrodynamics=hydrodynamics, allowed=FROZEN_FLOWS)
    y0 = compressed_state(fiber, kind)
    n = fiber.beads
    even = parity_bases(n)[0]
    flat = even.reshape(len(even), -1)

    def shape_rate(y: np.ndarray) -> np.ndarray:
        _, w, _ = model.velocities(y)
        return np.diff(w, axis=0).reshape(-1)

    cols = [
        (shape_rate(deformed(y0, epsilon * v, n)) - shape_rate(deformed(y0, -epsilon * v, n)))
        / (2.0 * epsilon)
        for v in even
    ]
    return flat @ np.array(cols).T


def growth_rate_linear(
    fiber: FiberParams, kind: str = "planar-extension", hydrodynamics: str = "free-draining"
) -> float:
    """Largest real part of the even block's eigenvalues [1/time at unit rate]: > 0 buckles."""
    jac = even_shape_jacobian(fiber, kind, hydrodynamics=hydrodynamics)
    return float(np.max(np.linalg.eigvals(jac).real))


def _with_stiffness(fiber: FiberParams, kb: float) -> FiberParams:
    from dataclasses import replace

    return replace(fiber, bending_stiffness=float(kb), twisting_stiffness=None)


def _bisect(grows, lo: float, hi: float, rel: float) -> float:
    """The ``k_b*`` in [lo, hi] where ``grows(kb)`` turns False (geometric bisection)."""
    if not grows(lo):
        raise ValueError(f"the fiber does not buckle even at k_b* = {lo:g}; lower the bound")
    if grows(hi):
        raise ValueError(f"the fiber buckles even at k_b* = {hi:g}; raise the bound")
    while hi / lo > 1.0 + rel:
        mid = math.sqrt(lo * hi)
        if grows(mid):
            lo = mid
        else:
            hi = mid
    return math.sqrt(lo * hi)


AFFINE_STIFFNESSES = (500.0, 2000.0)
"""The two ``k_b*`` whose Jacobians give it at every ``k_b*`` (``affine_jacobian``)."""


def affine_jacobian(
    fiber: FiberParams, kind: str = "planar-extension", hydrodynamics: str = "free-draining"
) -> tuple[np.ndarray, np.ndarray]:
    """``(J0, J1)`` with ``even_shape_jacobian = J0 + k_b* J1`` at ``fiber``'s twist ratio.

    At the straight state the flow's part does not depend on ``k_b*`` and the elastic part
    is proportional to it (the twist stiffness is ``twist_ratio k_b*``), so two Jacobians
    give every other one (to the rounding of the central differences; checked against
    direct Jacobians in tests/test_modes.py).
    """
    k1, k2 = AFFINE_STIFFNESSES
    j1 = even_shape_jacobian(_with_stiffness(fiber, k1), kind, hydrodynamics=hydrodynamics)
    j2 = even_shape_jacobian(_with_stiffness(fiber, k2), kind, hydrodynamics=hydrodynamics)
    slope = (j2 - j1) / (k2 - k1)
    return j1 - k1 * slope, slope


def critical_stiffness_linear(
    fiber: FiberParams,
    kind: str = "planar-extension",
    lo: float = 1e-3,
    hi: float = 1e12,
    rel: float = 1e-6,
    hydrodynamics: str = "free-draining",
) -> float:
    """``k_b*`` (at unit rate) where the linear growth rate of the C mode crosses 0: the
    frozen-time criterion, bisected on ``affine_jacobian`` (two Jacobians in all)."""
    base, slope = affine_jacobian(fiber, kind, hydrodynamics)
    return _bisect(
        lambda kb: float(np.max(np.linalg.eigvals(base + kb * slope).real)) > 0.0, lo, hi, rel
    )


def critical_stiffness_continuum(
    fiber: FiberParams, kind: str = "planar-extension", terms: int = 12
) -> float:
    """``k_b*`` (unit strain rate) of the continuum rod's C-mode buckling (module docstring).

    ``terms`` even Legendre polynomials ``P_2 .. P_2terms`` (each has zero mean); the
    maximum converges from below, to 1e-12 by 6 terms.
    """
    from numpy.polynomial import legendre
    from scipy.linalg import eigh

    grad = FlowParams(kind=_check_kind(kind)).velocity_gradient
    stretch, squeeze = float(grad[0, 0]), -float(grad[1, 1])
    spacing = fiber.spacing
    length = fiber.beads * spacing
    zeta = 3.0 / spacing
    x, w = legendre.leggauss(4 * terms + 8)
    s, ws = 0.5 * length * x, 0.5 * length * w
    tension = 0.5 * zeta * squeeze * (s * s - 0.25 * length * length)
    h, h1, h2 = [], [], []
    for k in range(1, terms + 1):
        c = np.zeros(2 * k + 1)
        c[-1] = 1.0
        h.append(legendre.legval(x, c))
        h1.append(legendre.legval(x, legendre.legder(c)) * (2.0 / length))
        h2.append(legendre.legval(x, legendre.legder(c, 2)) * (2.0 / length) ** 2)
    p, p1, p2 = np.array(h), np.array(h1), np.array(h2)  # (terms, nodes)
    drive = zeta * stretch * (p * ws) @ p.T - (p1 * ws * tension) @ p1.T
    bending = (p2 * ws) @ p2.T
    return float(eigh(drive, bending, eigvals_only=True).max()) / spacing


def chain_rigid_period(fiber: FiberParams, hydrodynamics: str = "free-draining") -> float:
    """Jeffery period [strain] of the rigid straight chain with this mobility."""
    from fibersim.model import rpy

    if _check_hydrodynamics(hydrodynamics) == "rpy":
        return rpy.rigid_period(fiber.beads, fiber.spacing)
    return initial.rigid_period(fiber)


def in_plane_even_basis(beads: int) -> np.ndarray:
    """The even (C) deformations that bend in the shear plane (rotations about Z): by the
    reflection ``z -> -z`` of a motion in that plane they evolve on their own."""
    even = parity_bases(beads)[0]
    return even[np.abs(even[:, :, 2]).sum(axis=1) > 0.0]


@dataclass
class FlipAmplification:
    """Growth of an in-plane C bend over the compression phase of one flip in shear.

    Attributes
    ----------
    bending_stiffness : float
        ``k_b*`` at unit shear rate.
    times : (K,) array
        From the fiber along the flow X, where the compression starts [strain].
    growth : (K,) array
        Largest singular value of the linearised flow map from 0 to each time on
        ``in_plane_even_basis``.
    amplification : float
        The largest singular value of the flow map between any two of the times: the
        growth of the C bend from the instant it starts to grow (1 when it decays all the
        way).
    """

    bending_stiffness: float
    times: np.ndarray
    growth: np.ndarray
    amplification: float


def flip_amplification(
    fiber: FiberParams,
    hydrodynamics: str = "free-draining",
    epsilon: float = 1e-4,
    samples: int = 80,
    rtol: float = 1e-7,
) -> FlipAmplification:
    """The one-flip amplification of a C bend in simple shear, from the start of compression.

    A straight fiber in the shear plane along the flow X enters compression (``p_x p_y``
    turns negative as it turns towards -Y) and is compressed, most strongly at 45 degrees,
    until it lies along the gradient, a quarter of its Jeffery period later. The flow map
    of the nonlinear model over that quarter (and 10 % more), differentiated by finite
    differences (one run per in-plane even basis vector, ``epsilon`` rad each), gives the
    growth ``g(t)``, its largest singular value. Near alignment the compression is weak and
    every bend decays first; the amplification is measured from where the growth starts,
    the flow map's norm from ``t'`` to ``t`` maximised over ``t' <= t`` (each interval's
    map from fresh deformations of the base state, so that a bend decayed by 1e-10 is not
    lost in the differences' noise). ``fibersim.studies.modes`` reads the growth over a
    whole period from the alignment instead, which is exactly 1 near the onset.
    """
    from fibersim.studies.modes import _deformation, _trajectory

    if not (epsilon > 0 and math.isfinite(epsilon)):
        raise ValueError(f"epsilon must be a positive finite number, got {epsilon!r}")
    if samples < 4:
        raise ValueError(f"samples must be >= 4, got {samples!r}")
    model = _model(fiber, "shear", hydrodynamics=hydrodynamics, allowed=("shear",))
    n = fiber.beads
    y0 = initial.straight(fiber, np.array([1.0, 0.0, 0.0]))
    times = np.linspace(0.0, 0.275 * chain_rigid_period(fiber, hydrodynamics), samples + 1)
    method, atol = "seulex3", rtol * epsilon
    base = _trajectory(model, y0, times, method, rtol, atol)
    basis = in_plane_even_basis(n)
    flat = basis.reshape(len(basis), -1)
    # the flow map interval by interval, each from fresh deformations of the base state:
    # a bend that decays by 1e-10 over the aligned phase stays above the differences' noise
    steps = []
    for k in range(samples):
        cols = []
        for v in basis:
            # the flow does not depend on time: each interval starts at t = 0
            stepper = Stepper(
                model, method, deformed(base[k], epsilon * v, n), rtol=rtol, atol=atol
            )
            stepper.advance_to(float(times[k + 1] - times[k]))
            cols.append(flat @ _deformation(stepper.y, base[k + 1], n).reshape(-1) / epsilon)
        steps.append(np.array(cols).T)
    growth = np.ones(samples + 1)
    amplification = 1.0
    m_from_start = np.eye(len(basis))
    for i in range(samples):
        m = np.eye(len(basis))
        for j in range(i, samples):
            m = steps[j] @ m
            amplification = max(amplification, float(np.linalg.norm(m, 2)))
        m_from_start = steps[i] @ m_from_start
        growth[i + 1] = float(np.linalg.norm(m_from_start, 2))
    return FlipAmplification(fiber.uniform_bending_stiffness, times, growth, amplification)


@dataclass
class Onset:
    """The buckling onset of a straight fiber on the compressional axis (frozen criterion).

    Attributes
    ----------
    beads, kind, hydrodynamics : the fiber's N, the flow, the mobility
    critical_bending_stiffness : ``k_b*`` at unit rate where the C mode stops decaying
    mu_bar, mu_bar_eps : its ``mu_bar`` (``fibersim.model.elastoviscous``, ``eps = d/L``)
    critical_drag_number : ``zeta gammadot L^4 / B`` at the onset, ``zeta = 3/l`` the
        free-draining chain's drag per length (the isotropic rod's 123.50 in planar
        extension, 247.01 in shear)
    continuum_model : ``isotropic`` (free-draining: local isotropic drag) or ``nonlocal``
        (RPY: Keller-Rubinow at the same ``eps``), ``fibersim.studies.continuum``
    continuum_bending_stiffness : that rod's threshold as a ``k_b*`` of this chain; None
        where the rod is not defined (Keller-Rubinow needs ``eps <= 0.088``: N >= 10 for the
        standard kappas)
    """

    beads: int
    kind: str
    hydrodynamics: str
    critical_bending_stiffness: float
    mu_bar: float
    mu_bar_eps: float
    critical_drag_number: float
    continuum_model: str
    continuum_bending_stiffness: float | None

    def to_dict(self) -> dict[str, Any]:
        from dataclasses import asdict

        return asdict(self)

    def text(self) -> str:
        rod = (
            "undefined at this eps (> 0.088)"
            if self.continuum_bending_stiffness is None
            else f"{self.continuum_bending_stiffness:.6g}"
        )
        return (
            f"N={self.beads} {self.kind} {self.hydrodynamics}: buckling onset (frozen "
            f"criterion) k_b*/rate = {self.critical_bending_stiffness:.6g}, mu_bar = "
            f"{self.mu_bar:.5g} (eps = d/L = {self.mu_bar_eps:.4g}), zeta gammadot L^4/B = "
            f"{self.critical_drag_number:.5g}; {self.continuum_model} rod {rod}"
        )


def onset(
    fiber: FiberParams, kind: str = "planar-extension", hydrodynamics: str = "free-draining"
) -> Onset:
    """The frozen-time onset of ``fiber`` (its ``k_b*`` is not used) and its continuum rod."""
    from fibersim.model import elastoviscous as ev
    from fibersim.studies import continuum

    kb = critical_stiffness_linear(fiber, kind, hydrodynamics=hydrodynamics)
    length, spacing = ev.contour_length(fiber), fiber.spacing
    eps = ev.slenderness(fiber)
    zeta_factor = 3.0 / spacing * length**4 / spacing  # zeta L^4 / B = this / k_b*
    kb_rod: float | None
    if hydrodynamics == "rpy":
        model = "nonlocal"
        try:
            mu_rod = continuum.flow_threshold(kind, "nonlocal", eps=eps)
            kb_rod = ev.bending_stiffness_for(mu_rod, fiber)
        except ValueError:  # too thick for slender-body theory (eps > 0.088, N <= 9)
            kb_rod = None
    else:
        model = "isotropic"
        kb_rod = zeta_factor / continuum.flow_threshold(kind, "isotropic")
    mu = ev.elastoviscous_number(fiber, 1.0, bending_stiffness=kb)
    assert mu is not None  # a rate of 1, never a still fluid
    return Onset(fiber.beads, kind, hydrodynamics, kb, mu, eps, zeta_factor / kb, model, kb_rod)


def bent_start(fiber: FiberParams, amplitude: float = 1e-4) -> np.ndarray:
    """The straight compressed state with every joint bent by ``amplitude`` [rad] about Z: a
    symmetric (C) arc in the XY plane, no net rotation."""
    d = np.zeros((fiber.beads - 1, 3))
    d[:, 2] = amplitude
    return deformed(compressed_state(fiber), d, fiber.beads)


def bend_amplitude(model: FiberModel, y: np.ndarray) -> float:
    """Root-mean-square joint bend angle of a state [rad]."""
    return float(np.sqrt(np.mean(model.bend_angles(y) ** 2)))


def growth_rate_numerical(
    fiber: FiberParams,
    kind: str = "planar-extension",
    amplitude: float = 1e-4,
    t1: float = 1.0,
    t2: float = 4.0,
    rtol: float = 1e-9,
    hydrodynamics: str = "free-draining",
) -> float:
    """``log(A(t2)/A(t1)) / (t2 - t1)`` of the rms bend ``A`` of the nonlinear model from
    ``bent_start`` [1/time at unit rate]; > 0: the bend grows (buckling).

    ``t1`` lets the faster C modes die out (their rates are tens of times larger near the
    threshold, docs/VALIDATION.md); the start is symmetric, so the fiber does not tilt.
    """
    model = _model(fiber, kind, hydrodynamics=hydrodynamics)
    stepper = Stepper(
        model, "seulex3", bent_start(fiber, amplitude), rtol=rtol, atol=rtol * amplitude
    )
    stepper.advance_to(t1)
    a1 = bend_amplitude(model, stepper.y)
    stepper.advance_to(t2)
    a2 = bend_amplitude(model, stepper.y)
    return math.log(a2 / a1) / (t2 - t1)


def critical_stiffness_numerical(
    fiber: FiberParams,
    kind: str = "planar-extension",
    lo: float = 100.0,
    hi: float = 1e5,
    rel: float = 1e-3,
    **kw,
) -> float:
    """``k_b*`` (unit strain rate) where the nonlinear model's bend stops growing."""
    return _bisect(
        lambda kb: growth_rate_numerical(_with_stiffness(fiber, kb), kind, **kw) > 0.0, lo, hi, rel
    )


@dataclass
class BucklingResult:
    """Critical stiffness both ways and the growth rates on a grid of ``k_b*``."""

    beads: int
    kind: str
    critical_linear: float
    critical_numerical: float
    critical_continuum: float
    stiffnesses: np.ndarray
    growth_linear: np.ndarray
    growth_numerical: np.ndarray
    params: dict[str, Any] = field(default_factory=dict)
    onset: Onset | None = None

    def to_dict(self) -> dict[str, Any]:
        """The ``--json`` entry of this N (docs/CLI.md, ``fibersim modes``)."""
        out = self.onset.to_dict() if self.onset is not None else {}
        out.update(
            critical_bending_stiffness_numerical=self.critical_numerical,
            growth=[
                {"bending_stiffness": float(kb), "linear": float(gl), "numerical": float(gn)}
                for kb, gl, gn in zip(
                    self.stiffnesses, self.growth_linear, self.growth_numerical, strict=True
                )
            ],
        )
        return out

    @property
    def agreement(self) -> float:
        """Relative difference of the two critical stiffnesses."""
        return abs(self.critical_numerical - self.critical_linear) / self.critical_linear

    def text(self) -> str:
        hydro = self.params.get("hydrodynamics", "free-draining")
        mu = "" if self.onset is None else f" (mu_bar {self.onset.mu_bar:.5g})"
        rod = "" if self.onset is None else f" ({self.onset.continuum_model})"
        return (
            f"N={self.beads} {self.kind}{'' if hydro == 'free-draining' else ' ' + hydro}: "
            f"critical k_b*/rate: linear (Jacobian) "
            f"{self.critical_linear:.6g}{mu}, numerical (nonlinear runs) "
            f"{self.critical_numerical:.6g} (relative difference {self.agreement:.1e}), "
            f"continuum rod{rod} {self.critical_continuum:.6g}"
        )


def buckling(
    fiber: FiberParams,
    kind: str = "planar-extension",
    stiffnesses=None,
    numerical_rel: float = 1e-5,
    hydrodynamics: str = "free-draining",
) -> BucklingResult:
    """Both critical stiffnesses of ``fiber`` (its ``k_b*`` only sets the grid's centre when
    ``stiffnesses`` is None) and the two growth rates on the grid."""
    first = onset(fiber, _check_kind(kind), hydrodynamics)
    crit_lin = first.critical_bending_stiffness
    crit_num = critical_stiffness_numerical(
        fiber,
        kind,
        lo=0.5 * crit_lin,
        hi=2.0 * crit_lin,
        rel=numerical_rel,
        hydrodynamics=hydrodynamics,
    )
    grid = (
        np.geomspace(0.25 * crit_lin, 4.0 * crit_lin, 9)
        if stiffnesses is None
        else np.asarray(stiffnesses, dtype=float)
    )
    lin = np.array(
        [growth_rate_linear(_with_stiffness(fiber, kb), kind, hydrodynamics) for kb in grid]
    )
    # a window of about 1.5 e-foldings keeps the bend small and above the tolerances
    num = np.array(
        [
            growth_rate_numerical(
                _with_stiffness(fiber, kb),
                kind,
                t2=1.0 + min(3.0, 1.5 / max(abs(g), 0.1)),
                hydrodynamics=hydrodynamics,
            )
            for kb, g in zip(grid, lin, strict=True)
        ]
    )
    return BucklingResult(
        fiber.beads,
        kind,
        crit_lin,
        crit_num,
        math.nan
        if first.continuum_bending_stiffness is None
        else first.continuum_bending_stiffness,
        grid,
        lin,
        num,
        {
            "kappa1": fiber.kappa1,
            "kappa2": fiber.kappa2,
            "twist_ratio": fiber.twist_ratio,
            "hydrodynamics": hydrodynamics,
        },
        first,
    )


def thresholds_markdown(results: list[BucklingResult]) -> str:
    """``buckling.md``: one row per result, the three critical ``k_b*`` per unit strain rate
    (6 significant digits) and how far the continuum rod is from the chain's linear value."""
    lines = [
        "# Buckling along the compressional axis (fibersim modes)",
        "",
        "| flow | N | critical k_b*/rate: linear | numerical (nonlinear runs) | continuum rod "
        "| continuum / linear - 1 | numerical / linear - 1 |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        lines.append(
            f"| {r.kind.removesuffix('-extension')} | {r.beads} | {r.critical_linear:.6g} | "
            f"{r.critical_numerical:.6g} | {r.critical_continuum:.6g} | "
            f"{100 * (r.critical_continuum / r.critical_linear - 1):.2g} % | {r.agreement:.1e} |"
        )
    return "\n".join(lines) + "\n"


def write_outputs(results: list[BucklingResult], out: str | os.PathLike) -> dict[str, str]:
    """``buckling.csv``, ``buckling.png`` and ``buckling.md`` (``thresholds_markdown``) in
    ``out``, each written atomically."""
    from fibersim.io.atomic import save_figure, write_csv, write_text
    from fibersim.studies.modes import check_output_folder

    out = check_output_folder(out)
    rows = [
        {
            "beads": r.beads,
            "flow": r.kind,
            "bending_stiffness": f"{kb:.6g}",
            "growth_rate_linear": f"{gl:.6g}",
            "growth_rate_numerical": f"{gn:.6g}",
        }
        for r in results
        for kb, gl, gn in zip(r.stiffnesses, r.growth_linear, r.growth_numerical, strict=True)
    ]
    csv_path = os.path.join(out, "buckling.csv")
    write_csv(csv_path, rows, CSV_COLUMNS)
    png_path = os.path.join(out, "buckling.png")
    save_figure(plot_buckling(results), png_path)
    md_path = os.path.join(out, "buckling.md")
    write_text(md_path, thresholds_markdown(results))
    return {"csv": csv_path, "png": png_path, "md": md_path}


def plot_buckling(results: list[BucklingResult]):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for r in results:
        (line,) = ax.plot(
            r.stiffnesses, r.growth_linear, "o-", label=f"N={r.beads}, {r.kind}: linear (Jacobian)"
        )
        ax.plot(
            r.stiffnesses,
            r.growth_numerical,
            "x",
            color=line.get_color(),
            ms=9,
            label=f"N={r.beads}, {r.kind}: nonlinear runs",
        )
        ax.axvline(r.critical_linear, color=line.get_color(), lw=0.8, ls=":")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel("k_b* / strain rate")
    ax.set_ylabel("growth rate of the C bend [strain rate]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("A straight fiber along the compressional axis: buckling", fontsize=10)
    fig.tight_layout()
    return fig
