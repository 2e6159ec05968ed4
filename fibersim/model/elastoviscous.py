"""The elasto-viscous number ``mu_bar`` of the bead chain (the field's one number).

Today's flexible-fiber literature (Becker & Shelley, PRL 87, 198301, 2001; Tornberg &
Shelley, J. Comput. Phys. 196, 8, 2004; Liu et al., PNAS 115, 7090, 2018; du Roure et al.,
Annu. Rev. Fluid Mech. 51, 539, 2019) describes a fiber in a flow of rate ``gammadot`` by

    mu_bar = 8 pi eta gammadot L^4 / (B c),     c = -ln(eps^2 e),

the ratio of the viscous drag across a length ``L`` to the bending restoring force. For the
chain (docs/MODEL.md, "Units": ``eta = 1/pi``, so ``8 pi eta = 8``):

* ``B = k_b* l``, the chain's long-wave bending modulus (energy ``(k_b/2) theta^2`` per
  joint, ``theta = l kappa`` at curvature ``kappa``), ``l = 1 + kappa1 + kappa2`` the bead
  spacing;
* ``L = N l`` (each bead carries one spacing; the nominal ``a_r = 1 + (N - 1) l`` is shorter
  by ``l - 1``);
* ``eps = d/L = 1/(N l)``, the bead diameter over the length.

**Why ``d/L``.** Slender-body theory's ``eps`` is a radius over the length (the maximum
radius of Tornberg & Shelley's spheroid). The chain is not a spheroid: the Keller-Rubinow rod
buckles at the RPY chain's threshold for ``eps`` = 0.80-0.87 ``d/L`` (N = 15-60,
docs/VALIDATION.md "The continuum limit"), so the bead diameter, not its radius ``a = d/2``,
is the radius of the equivalent slender body; ``d/L`` is also the convention of the numbers
the issue that asked for ``mu_bar`` quotes (issue 24). With ``eps = a/L`` instead,
``c_a = c + 2 ln 2`` and ``mu_bar_a = mu_bar c / c_a`` (``c = 4.78`` and ``c_a = 6.17`` for
the standard N = 15 fiber).

``gammadot`` is ``FlowParams.shear_rate``: the shear rate, the strain rate of the extensional
flows, the wall shear rate of the parabolic flow, the factor on ``G`` of ``linear``. A still
fluid has no ``mu_bar``.
"""

from __future__ import annotations

import math

from fibersim.model.rpy import EIGHT_PI_ETA
from fibersim.params import FiberParams, FlowParams


def slenderness_log(eps: float) -> float:
    """``c = -ln(eps^2 e)`` of slender-body theory (``eps`` a radius over the length).

    ValueError unless ``0 < eps < 1``.
    """
    if not (0.0 < eps < 1.0 and math.isfinite(eps)):
        raise ValueError(f"eps must be in (0, 1), got {eps!r}")
    return -math.log(eps * eps * math.e)


def contour_length(fiber: FiberParams) -> float:
    """``L = N l`` [bead diameters]."""
    return fiber.beads * fiber.spacing


def slenderness(fiber: FiberParams) -> float:
    """``eps = d/L = 1/(N l)`` (module docstring: why the diameter)."""
    return 1.0 / contour_length(fiber)


def _rate(flow: FlowParams | float) -> float:
    rate = float(flow) if isinstance(flow, int | float) else float(flow.shear_rate)
    if not (rate > 0.0 and math.isfinite(rate)):
        raise ValueError(f"the flow's rate must be a positive finite number, got {rate!r}")
    return rate


def _factor(fiber: FiberParams) -> float:
    """``8 pi eta L^4 / (l c)``: ``mu_bar = factor gammadot / k_b*``."""
    length = contour_length(fiber)
    return EIGHT_PI_ETA * length**4 / (fiber.spacing * slenderness_log(slenderness(fiber)))


def elastoviscous_number(
    fiber: FiberParams, flow: FlowParams | float = 1.0, bending_stiffness: float | None = None
) -> float | None:
    """``mu_bar = 8 pi eta gammadot L^4 / (B c)`` of ``fiber`` in ``flow``.

    Parameters
    ----------
    fiber : FiberParams
        Its ``bending_stiffness`` (the mean over the joints) unless ``bending_stiffness``
        is given.
    flow : FlowParams or float
        The flow (``gammadot = shear_rate``; a still fluid gives None) or the rate itself.
    bending_stiffness : float, optional
        ``k_b*`` [torque per radian] in place of the fiber's (e.g. a critical one).

    Returns
    -------
    float or None
        ``mu_bar`` (dimensionless, ``eps = d/L``); None in a still fluid.
    """
    if isinstance(flow, FlowParams) and flow.kind == "none":
        return None
    kb = fiber.uniform_bending_stiffness if bending_stiffness is None else bending_stiffness
    if not (kb > 0.0 and math.isfinite(kb)):
        raise ValueError(f"bending_stiffness must be a positive finite number, got {kb!r}")
    return _factor(fiber) * _rate(flow) / float(kb)


def bending_stiffness_for(
    mu_bar: float, fiber: FiberParams, flow: FlowParams | float = 1.0
) -> float:
    """The ``k_b*`` [torque per radian] at which ``fiber`` in ``flow`` has ``mu_bar``
    (the inverse of ``elastoviscous_number``; ``fiber``'s own stiffness is not used)."""
    if not (mu_bar > 0.0 and math.isfinite(mu_bar)):
        raise ValueError(
            f"elastoviscous_number (mu_bar) must be a positive finite number, got {mu_bar!r}"
        )
    if isinstance(flow, FlowParams) and flow.kind == "none":
        raise ValueError(
            "elastoviscous_number (mu_bar) needs a flow: a still fluid (flow none) has none"
        )
    return _factor(fiber) * _rate(flow) / float(mu_bar)


__all__ = [
    "EIGHT_PI_ETA",
    "bending_stiffness_for",
    "contour_length",
    "elastoviscous_number",
    "slenderness",
    "slenderness_log",
]
