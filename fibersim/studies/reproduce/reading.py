"""The readings of the paper's open choices: the factors of the flexible results.

The paper leaves some choices open (how C0 maps to a start angle, which twist angle, whether
neighbouring beads repel, the tolerance); a ``Reading`` fixes them, plus two factors that
are not the paper's (a permanently curved fiber, bead-bead hydrodynamics). The default is the
reading that reproduces Tables II and III best (docs/VALIDATION.md, "Sensitivity").
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from fibersim.parameters import ACCURACY_PRESETS, MAX_INTRINSIC_CURVATURE_DEG
from fibersim.params import HYDRODYNAMICS

READING_OPTIONS = (
    "c0_mapping",
    "twist_definition",
    "neighbour_repulsion",
    "rtol",
    "intrinsic_curvature_deg",
    "hydrodynamics",
)
"""The ``Reading`` fields the command line sets (``--c0-mapping`` ... ``--hydrodynamics``)."""


@dataclass(frozen=True)
class Reading:
    """The choices the paper leaves open, as sweep parameters.

    Attributes
    ----------
    c0_mapping : {"equivalent", "nominal"}
        Aspect ratio that maps C0 to the start angle: the chain's rigid equivalent
        one (closed form) or the nominal ``a_r`` (docs/MODEL_CHOICES.md).
    twist_definition : {"projection", "swing-twist"}
        The paper's projection twist angle, or the energy-consistent one.
    neighbour_repulsion : bool
        Repulsion between neighbouring beads of the chain.
    rtol : float
        Integrator tolerance (``atol = rtol / 100``).
    intrinsic_curvature_deg : float
        A permanent curvature of the fiber, degrees per joint, bent towards +Y at the start
        (azimuth 0; docs/MODEL.md). 0, the default: the paper's straight fiber. Not an open
        choice of the paper but an imperfection (docs/VALIDATION.md, "Imperfect fibers").
    hydrodynamics : {"free-draining", "rpy"}
        Bead-bead hydrodynamic interactions (``ModelParams.hydrodynamics``): the paper's
        free-draining beads (default) or the Rotne-Prager-Yamakawa mobility. Not an open
        choice of the paper but the question it ends with (docs/VALIDATION.md,
        "Hydrodynamic interactions").
    """

    c0_mapping: str = "nominal"
    twist_definition: str = "projection"
    neighbour_repulsion: bool = False
    rtol: float = ACCURACY_PRESETS["orbit"]
    intrinsic_curvature_deg: float = 0.0
    hydrodynamics: str = "free-draining"

    def __post_init__(self) -> None:
        if self.hydrodynamics not in HYDRODYNAMICS:
            raise ValueError(
                f"hydrodynamics must be one of {HYDRODYNAMICS}, got {self.hydrodynamics!r}"
            )
        deg = float(self.intrinsic_curvature_deg)
        top = MAX_INTRINSIC_CURVATURE_DEG  # the fiber's own limit (fibersim.parameters)
        if not (math.isfinite(deg) and abs(deg) <= top):
            raise ValueError(
                f"intrinsic-curvature must be in [-{top:g}, {top:g}] degrees per joint, "
                f"got {self.intrinsic_curvature_deg!r}"
            )
        object.__setattr__(self, "intrinsic_curvature_deg", deg)

    @property
    def tag(self) -> str:
        """Short name of the reading, e.g. ``default`` or ``equivalent``."""
        diffs = [f"{k}={v}" for k, v in asdict(self).items() if v != getattr(DEFAULT_READING, k)]
        if not diffs:
            return "default"
        return "_".join(
            d.replace("c0_mapping=", "")
            .replace("twist_definition=", "")
            .replace("neighbour_repulsion=True", "neighbour")
            .replace("intrinsic_curvature_deg=", "curved")
            .replace("hydrodynamics=", "")
            .replace("rtol=", "rtol")
            for d in diffs
        )


DEFAULT_READING = Reading()
"""The reading that reproduces Tables II and III best (the sensitivity study,
docs/VALIDATION.md): nominal C0 mapping, the paper's projection twist, no neighbour
repulsion, rtol 1e-6, the ``orbit`` accuracy preset (at 1e-5 the integration error alone
drifts a stiff fiber by 0.02-0.03 deg of lambda_xz per period, half the 0.05 deg/period
drift threshold; ``benchmarks/tolerance_study.py`` finds a drift label moved at 3e-5)."""
SENSITIVITY_READINGS = (
    DEFAULT_READING,
    Reading(c0_mapping="equivalent"),
    Reading(twist_definition="swing-twist"),
    Reading(neighbour_repulsion=True),
    Reading(rtol=1e-5),
    Reading(rtol=1e-4),
)
"""The default plus one factor changed at a time (open choices (a)-(d), docs/VALIDATION.md)."""
