"""The declaration of every flat parameter, once: name, type, default, range, unit, words.

``TABLE`` holds one ``Parameter`` per flat name (the names of sweeps, plots and their tables).
Everything that shows or takes a parameter is built from it: the options of
``fibersim simulate`` (``fibersim.cli.options``), the defaults of the frozen dataclasses and
of ``RunConfig``, the views ``fibersim.params.PARAMETERS`` / ``INT_PARAMETERS`` / ... that
the sweeps read, the app's controls with their ranges, labels, hints and live/restart
split (``app.presets``, ``app.controls``), and the parameter list of docs/CLI.md
(``markdown_table``, checked by a test against the committed block).

Values are in model units (docs/MODEL.md: bead diameters, inverse shear rates, radians);
``degrees=True`` marks the angles that the command line and the app take in degrees.

This module imports nothing of fibersim: it sits below ``fibersim.params``, which checks
the values (the dataclasses' ``__post_init__``) and re-exports the choice tuples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

# Choices -------------------------------------------------------------------------------------
FLOWS = ("shear", "parabolic", "none", "planar-extension", "uniaxial-extension", "linear")
TWIST_DEFINITIONS = ("projection", "swing-twist")
C0_MAPPINGS = ("equivalent", "nominal")
HYDRODYNAMICS = ("free-draining", "rpy")
"""Bead-bead hydrodynamics: none (the paper's free-draining beads) or the Rotne-Prager-Yamakawa
mobility of translation and rotation (docs/MODEL.md, "Hydrodynamic interactions")."""
INITIAL_KINDS = ("orbit", "angles", "arc")

DEFAULT_WALL_ROUGHNESS = 0.05
"""Default wall roughness ``delta_r`` [bead diameters]: the paper's own reading of its wall,
whose ``delta_shift = 0.05`` it takes for ~500 nm of surface roughness on beads of ~10 um
(docs/MODEL_CHOICES.md). 0 is the smooth wall of the paper's equations."""

ACCURACY_PRESETS = {"standard": 1e-4, "orbit": 1e-6}
"""Relative tolerances by purpose, chosen by measurement (``benchmarks/tolerance_study.py``,
docs/INTEGRATORS.md, "Default tolerance"): the loosest ``rtol`` whose answers equal those
at rtol 1e-8 over the study's cases with a factor 2 to spare on every numeric bound.
``standard`` (the default everywhere): periods to 1e-4 (Figs. 4-5 and N = 100), the wall
runs of Figs. 7-9, the class of motion (Table III, the curved-fiber class map) and the
app's display. ``orbit``: a measured orbit constant to 1e-4 (Fig. 6, Table I) and the
drift direction of Table II, which the integration error alone moves at the standard
tolerance. ``fibersim simulate --accuracy NAME`` takes one."""
DEFAULT_ACCURACY = "standard"
DEFAULT_RTOL = ACCURACY_PRESETS[DEFAULT_ACCURACY]
"""The one default relative tolerance: command line, ``RunConfig``, sweeps and the app's
display alike (before 0.4: 1e-5 and the app 1e-4; ``RunConfig`` 1e-6 before 0.3)."""
ATOL_PER_RTOL = 1e-2
"""Without an ``atol``, ``atol = ATOL_PER_RTOL * rtol`` (``rtol/100``) everywhere."""
DEFAULT_PERIODS = 2.0
"""The command line's duration when neither ``--periods`` nor ``--time`` is given (rigid
periods; ``RunConfig`` itself demands exactly one of the two)."""

MAX_BENDING_STIFFNESS = 1e12
"""Largest ``k_b*`` (per joint): the stiffest measured to finish (ros34pw2, 2 periods of the
standard fiber in ~10 s, 7 300 steps per 0.2 period and 10 times more per factor 1000);
1e100 overflowed the stiff solver (ZeroDivisionError). A practically rigid fiber needs no more
than ~1e6."""
MAX_INTRINSIC_CURVATURE_DEG = 85.0
"""Largest ``|intrinsic_curvature|`` in degrees per joint: at 90 (a right angle at every
joint) the run stalls (the step size collapses to ~1e-8); 85 is the largest measured to finish
(standard fiber, ~10 s per 0.2 period)."""

SECTIONS = ("fiber", "flow", "wall", "model", "run")
"""Where a flat parameter lands: ``FiberParams``, ``FlowParams``, ``WallParams``,
``ModelParams`` itself, ``fibersim.simulate.RunConfig``."""


@dataclass(frozen=True)
class AppControl:
    """How the app shows one parameter (``app.presets.AppSettings`` field ``setting``).

    Parameters
    ----------
    setting : str
        The ``AppSettings`` field.
    handle : str
        The ``Controls`` attribute of the widget (tests and clients use it), and its key in
        ``app.controls.LABELS``.
    widget : {"slider", "checkbox", "dropdown", "log-slider", "orbit-slider"}
        ``log-slider``: a log10 slider with the exact number box ``handle2`` beside it;
        ``orbit-slider``: a slider of ``C0/(1+C0)`` with the text box ``handle2``.
    label, hint : str
        The widget's label and its hint, in plain words.
    words : str
        The parameter in a refusal message ("twist ratio (k_t*/k_b*) must be between ...").
    low, high, step : float or None
        The range the app offers (in the app's unit: degrees for angles) and the slider step;
        a value outside is refused with a message, never clamped.
    live : bool
        True: a change applies while the fiber runs (the model is swapped); False: restart.
    position : int
        Order in its folder ("Change while it runs" or "Start again with").
    default : Any
        The app's start value when it differs from the parameter's (``None``: the same).
    digits : int or None
        Decimals the slider shows (``None``: the value as it is).
    choices : tuple of (label, value)
        A dropdown's entries (``value`` of the parameter each one sets).
    handle2, label2, hint2 : str
        The paired box of ``log-slider`` and ``orbit-slider``.
    """

    setting: str
    handle: str
    widget: str
    label: str
    hint: str
    words: str
    live: bool
    position: int
    low: float | None = None
    high: float | None = None
    step: float | None = None
    default: Any = None
    digits: int | None = None
    choices: tuple[tuple[str, str], ...] = ()
    handle2: str = ""
    label2: str = ""
    hint2: str = ""


@dataclass(frozen=True)
class Parameter:
    """One flat parameter.

    Parameters
    ----------
    name : str
        The flat name (sweeps, tables; ``--name-with-dashes`` on the command line).
    section, field : str
        Where it lands (``SECTIONS``) and the field there.
    type : type
        ``int``, ``float``, ``bool`` or ``str`` (of one value; ``per_joint`` floats may also
        be one value per joint, ``velocity_gradient`` nine numbers).
    default : Any
        The default in model units; ``None`` when a rule decides (``default_words``).
    unit : str
        Unit in model units ("" for pure numbers).
    label : str
        Words for people (the docs' and messages' name of the quantity).
    hint : str
        One line on what it does (the command line's help, before the range and default).
    low, high : float or None
        Valid range (model units); ``low_open`` excludes ``low``, ``high_open`` ``high``;
        ``allow_inf``: infinity is a valid value (``orbit_constant``).
    choices : tuple of str
        The valid values of a ``str`` parameter (``method``: empty here, the integrator
        registry's names plus ``auto``, read by the layers that know the registry).
    per_joint : bool
        A scalar or one value per joint.
    degrees : bool
        The command line and the app take it in degrees.
    cli : bool
        An option of ``fibersim simulate``.
    metavar : str
        The option's placeholder in help and docs.
    default_words : str
        How the default reads when it is not just the value ("25; 50 with --wall").
    doc : str
        More words for the docs' table (after ``hint``).
    app : AppControl or None
        The app's control of it.
    """

    name: str
    section: str
    field: str
    type: type
    default: Any
    unit: str
    label: str
    hint: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    allow_inf: bool = False
    choices: tuple[str, ...] = ()
    per_joint: bool = False
    degrees: bool = False
    cli: bool = True
    metavar: str = ""
    default_words: str = ""
    doc: str = ""
    app: AppControl | None = None

    @property
    def flag(self) -> str:
        """The command-line option, ``--name-with-dashes``."""
        return "--" + self.name.replace("_", "-")

    def cli_default(self) -> Any:
        """The default in the command line's unit (degrees for angles)."""
        if self.degrees and isinstance(self.default, float):
            return math.degrees(self.default)
        return self.default

    def range_words(self, degrees: bool = False) -> str:
        """The valid range as an interval, ``in [0, 10]`` (degrees if asked), or ``""``."""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        if self.type is bool or (self.low is None and self.high is None):
            return ""
        scale = (lambda x: math.degrees(x)) if degrees and self.degrees else (lambda x: x)
        lo = "-inf" if self.low is None else _num(scale(self.low))
        hi = "inf" if self.high is None else _num(scale(self.high))
        left = "(" if self.low_open or self.low is None else "["
        right = ")" if self.high_open or (self.high is None and not self.allow_inf) else "]"
        return f"in {left}{lo}, {hi}{right}"

    def default_text(self, degrees: bool = False) -> str:
        """The default as the command line and the docs show it."""
        if self.default_words:
            return self.default_words
        value = self.cli_default() if degrees else self.default
        if self.type is bool:
            return "on" if value else "off"
        if value is None:
            return "none"
        if isinstance(value, float):
            if abs(value - 2.0 / 3.0) < 1e-15:
                return "2/3"
            return _num(value)
        if isinstance(value, int):
            return _num(value)
        return str(value)


def _num(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if abs(x - math.pi) < 1e-12:
        return "pi"
    return f"{x:g}".replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


def _ctl(**kw: Any) -> AppControl:
    return AppControl(**kw)


TABLE: tuple[Parameter, ...] = (
    # fiber -----------------------------------------------------------------------------------
    Parameter(
        "beads",
        "fiber",
        "beads",
        int,
        15,
        "",
        "number of beads N",
        "number of beads N",
        2,
        2000,
        metavar="N",
        app=_ctl(
            setting="beads",
            handle="beads",
            widget="slider",
            label="number of beads (N)",
            words="beads (N)",
            hint="more beads: a longer, thinner fiber (restarts)",
            live=False,
            position=0,
            low=2,
            high=60,
            step=1,
        ),
    ),
    Parameter(
        "kappa1",
        "fiber",
        "kappa1",
        float,
        0.1,
        "bead diameters",
        "rod extension kappa1 (ball end)",
        "rod extension kappa1 at the ball end",
        0.0,
        10.0,
        metavar="K1",
    ),
    Parameter(
        "kappa2",
        "fiber",
        "kappa2",
        float,
        0.1,
        "bead diameters",
        "rod extension kappa2 (socket end)",
        "rod extension kappa2 at the socket end",
        0.0,
        10.0,
        metavar="K2",
    ),
    Parameter(
        "bending_stiffness",
        "fiber",
        "bending_stiffness",
        float,
        2500.0,
        "torque per radian",
        "bending stiffness k_b*",
        "k_b*",
        0.0,
        MAX_BENDING_STIFFNESS,
        low_open=True,
        per_joint=True,
        metavar="KB",
        doc="stiffer ones overflow the stiff solver; ~1e6 is practically rigid",
        app=_ctl(
            setting="bending_stiffness",
            handle="kb_slider",
            widget="log-slider",
            label="bending stiffness (k_b*)",
            words="bending stiffness (k_b*)",
            hint="how hard the fiber is to bend: 10 is floppy, 2500 practically "
            "rigid; applied at once",
            live=True,
            position=0,
            low=10.0,
            high=10000.0,
            step=0.01,
            handle2="kb_number",
            label2="exact bending stiffness (k_b*)",
            hint2="type a value from 10 to 10000; others are refused with a message",
        ),
    ),
    Parameter(
        "twist_ratio",
        "fiber",
        "twist_ratio",
        float,
        2.0 / 3.0,
        "",
        "twist ratio k_t*/k_b*",
        "k_t*/k_b*",
        0.0,
        1e6,
        metavar="R",
        app=_ctl(
            setting="twist_ratio",
            handle="twist",
            widget="slider",
            label="twisting / bending stiffness (k_t*/k_b*)",
            words="twist ratio (k_t*/k_b*)",
            hint="how hard it is to twist the fiber, compared with bending it; applied at once",
            live=True,
            position=1,
            low=0.0,
            high=2.0,
            step=0.01,
            digits=2,
        ),
    ),
    Parameter(
        "twisting_stiffness",
        "fiber",
        "twisting_stiffness",
        float,
        None,
        "torque per radian",
        "twisting stiffness k_t*",
        "k_t* per joint, overrides the twist ratio",
        0.0,
        None,
        per_joint=True,
        cli=False,
        default_words="twist_ratio * k_b*",
    ),
    Parameter(
        "bend_eq",
        "fiber",
        "bend_eq",
        float,
        0.0,
        "rad",
        "equilibrium bend angle",
        "rest bend angle per joint (a cone of rest directions)",
        0.0,
        math.pi,
        high_open=True,
        per_joint=True,
        cli=False,
    ),
    Parameter(
        "twist_eq",
        "fiber",
        "twist_eq",
        float,
        0.0,
        "rad",
        "equilibrium twist angle",
        "rest twist angle per joint",
        -math.pi,
        math.pi,
        low_open=True,
        high_open=True,
        per_joint=True,
        cli=False,
    ),
    Parameter(
        "repulsion_strength",
        "fiber",
        "repulsion_strength",
        float,
        1.0,
        "force",
        "repulsion strength F0*",
        "F0*",
        0.0,
        1e6,
        metavar="F0",
    ),
    Parameter(
        "neighbour_repulsion",
        "fiber",
        "neighbour_repulsion",
        bool,
        False,
        "",
        "neighbour repulsion",
        "joint neighbours repel too",
    ),
    Parameter(
        "twist_definition",
        "fiber",
        "twist_definition",
        str,
        "projection",
        "",
        "twist definition",
        "twist angle (projection: the paper's)",
        choices=TWIST_DEFINITIONS,
    ),
    Parameter(
        "intrinsic_curvature",
        "fiber",
        "intrinsic_curvature",
        float,
        0.0,
        "rad per joint",
        "intrinsic curvature",
        "permanent curvature: rest bend per joint (0: straight, the paper's fiber)",
        -math.radians(MAX_INTRINSIC_CURVATURE_DEG),
        math.radians(MAX_INTRINSIC_CURVATURE_DEG),
        per_joint=True,
        degrees=True,
        metavar="DEG",
        doc='docs/MODEL.md "Intrinsic curvature"; at 90 degrees the step size collapses '
        "and the run stalls",
        app=_ctl(
            setting="curvature",
            handle="curvature",
            widget="slider",
            label="fiber curvature (imperfection), degrees per joint",
            words="fiber curvature (degrees per joint)",
            hint="real fibers are slightly curved; a perfectly straight one never "
            "makes a U-turn, 0.5 is enough (applied at once)",
            live=True,
            position=5,
            low=0.0,
            high=2.0,
            step=0.05,
        ),
    ),
    Parameter(
        "curvature_azimuth",
        "fiber",
        "curvature_azimuth",
        float,
        0.0,
        "rad per joint",
        "curvature azimuth",
        "direction of the permanent curvature about the rod; 0 bends a straight start towards +Y",
        -2.0 * math.pi,
        2.0 * math.pi,
        per_joint=True,
        degrees=True,
        metavar="DEG",
    ),
    # flow ------------------------------------------------------------------------------------
    Parameter(
        "flow",
        "flow",
        "kind",
        str,
        "shear",
        "",
        "flow",
        "ambient flow; the last three are U = G . r about the origin: planar-extension "
        "(stretching along X, compression along Y), uniaxial-extension (stretching "
        "along X) and linear (with --velocity-gradient); they need --time and no --wall",
        choices=FLOWS,
        doc='docs/MODEL.md "General linear flows"',
        app=_ctl(
            setting="flow",
            handle="flow",
            widget="dropdown",
            label="flow",
            words="flow",
            hint="simple shear: the liquid's speed grows evenly with height; "
            "parabolic: a channel flow, fastest in the middle; extension: the "
            "liquid is stretched along X and squeezed along Y (no wall; a "
            "fiber along Y buckles if it is soft enough)",
            live=True,
            position=2,
            choices=(
                ("simple shear", "shear"),
                ("parabolic", "parabolic"),
                ("planar extension (squeezed along Y)", "planar-extension"),
                ("uniaxial extension (squeezed along Y and Z)", "uniaxial-extension"),
            ),
        ),
    ),
    Parameter(
        "channel_height",
        "flow",
        "channel_height",
        float,
        25.0,
        "bead diameters",
        "channel height H",
        "H: sets the wall at y = -H/2 and the parabola",
        0.0,
        1e9,
        low_open=True,
        metavar="H",
        default_words="25; 50 with --wall",
    ),
    Parameter(
        "shear_rate",
        "flow",
        "shear_rate",
        float,
        1.0,
        "1/time unit",
        "shear rate",
        "scale factor on the velocity",
        0.0,
        1e6,
        low_open=True,
        cli=False,
    ),
    Parameter(
        "velocity_gradient",
        "flow",
        "velocity_gradient",
        float,
        None,
        "",
        "velocity gradient G",
        "flow linear only (required there): U_i = G_ij r_j, nine numbers row-major "
        "(G12 = dU_x/dy: simple shear is 0,1,0,0,0,0,0,0,0), traceless within 1e-9",
        -1e6,
        1e6,
        metavar="G11,G12,...,G33",
        default_words="none",
        doc="exit 2 otherwise, naming velocity_gradient, its values and the trace",
    ),
    # wall ------------------------------------------------------------------------------------
    Parameter(
        "wall",
        "wall",
        "enabled",
        bool,
        False,
        "",
        "wall",
        "lower wall at y = -H/2 with repulsion",
        app=_ctl(
            setting="wall",
            handle="wall",
            widget="checkbox",
            label="wall below the fiber",
            words="wall",
            hint="a flat wall at the bottom of the channel; the fiber can hit it "
            "and vault over (restarts)",
            live=False,
            position=2,
        ),
    ),
    Parameter(
        "wall_hydrodynamics",
        "wall",
        "hydrodynamics",
        bool,
        True,
        "",
        "wall hydrodynamics",
        "wall-corrected drag when the wall is on",
    ),
    Parameter(
        "wall_shift",
        "wall",
        "shift",
        float,
        0.0,
        "bead diameters",
        "wall shift",
        "delta_shift of the wall repulsion",
        0.0,
        10.0,
        metavar="D",
        app=_ctl(
            setting="wall_shift",
            handle="wall_shift",
            widget="slider",
            label="wall push range (delta_shift)",
            words="wall shift (delta_shift)",
            hint="how far from the wall its push reaches (only with the wall on)",
            live=True,
            position=4,
            low=0.0,
            high=0.5,
            step=0.01,
            default=0.05,
        ),
    ),
    Parameter(
        "wall_roughness",
        "wall",
        "roughness",
        float,
        DEFAULT_WALL_ROUGHNESS,
        "bead diameters",
        "wall roughness",
        "delta_r: lubrication cut-off and asperity contact (0: the paper's smooth wall)",
        0.0,
        0.5,
        metavar="R",
        doc="docs/MODEL_CHOICES.md",
    ),
    # bead hydrodynamics ----------------------------------------------------------------------
    Parameter(
        "hydrodynamics",
        "model",
        "hydrodynamics",
        str,
        "free-draining",
        "",
        "bead-bead hydrodynamics",
        "bead-bead hydrodynamic interactions: free-draining (none, the paper's) or rpy "
        "(Rotne-Prager-Yamakawa; not with --wall)",
        choices=HYDRODYNAMICS,
        doc="free-draining is the paper's model, every number unchanged; rpy is the "
        "Rotne-Prager-Yamakawa mobility of translation and rotation, no stresslets "
        "(docs/MODEL.md); rpy with --wall is refused (exit 2): the wall-corrected "
        "form is not implemented",
        app=_ctl(
            setting="hydrodynamics",
            handle="hydrodynamics",
            widget="dropdown",
            label="hydrodynamic interactions between beads",
            words="hydrodynamic interactions",
            hint="on: each bead stirs the liquid around the others (the fiber "
            "turns a little slower); off: every bead feels only the flow, as "
            "in the paper. Applied at once; not with the wall",
            live=True,
            position=3,
            choices=(
                ("off (free-draining, the paper's)", "free-draining"),
                ("on (Rotne-Prager-Yamakawa)", "rpy"),
            ),
        ),
    ),
    # run -------------------------------------------------------------------------------------
    Parameter(
        "initial",
        "run",
        "initial",
        str,
        "orbit",
        "",
        "initial state",
        "straight on orbit C0 in the XZ plane (orbit), along --theta0/--phi0 (angles) "
        "or an arc along X (arc)",
        choices=INITIAL_KINDS,
    ),
    Parameter(
        "orbit_constant",
        "run",
        "orbit_constant",
        float,
        math.inf,
        "",
        "orbit constant C0",
        "initial orbit constant C0, inf accepted",
        0.0,
        None,
        allow_inf=True,
        metavar="C0",
        app=_ctl(
            setting="orbit_constant",
            handle="c0_slider",
            widget="orbit-slider",
            label="how far the fiber tilts out of the shear plane (orbit constant C0)",
            words="orbit constant (C0)",
            hint="0: the fiber starts along the vorticity axis Z and spins; inf: "
            "it starts in the flow plane and tumbles end over end (restarts)",
            live=False,
            position=1,
            low=0.0,
            high=math.inf,
            step=0.001,
            default=1.0,
            handle2="c0_text",
            label2="exact orbit constant (C0)",
            hint2="a number from 0 up, or inf (restarts)",
        ),
    ),
    Parameter(
        "c0_mapping",
        "run",
        "c0_mapping",
        str,
        "equivalent",
        "",
        "C0 mapping",
        "aspect ratio turning C0 into the start angle",
        choices=C0_MAPPINGS,
    ),
    Parameter(
        "theta0",
        "run",
        "theta0",
        float,
        0.5 * math.pi,
        "rad",
        "start polar angle",
        "start angle from Z (with --initial angles)",
        0.0,
        math.pi,
        degrees=True,
        metavar="DEG",
    ),
    Parameter(
        "phi0",
        "run",
        "phi0",
        float,
        0.5 * math.pi,
        "rad",
        "start azimuth",
        "start angle from Y (with --initial angles)",
        -2.0 * math.pi,
        2.0 * math.pi,
        degrees=True,
        metavar="DEG",
    ),
    Parameter(
        "init_bend",
        "run",
        "init_bend",
        float,
        0.0,
        "rad per joint",
        "initial bend",
        "initial bend per joint",
        0.0,
        3.14,
        degrees=True,
        metavar="DEG",
    ),
    Parameter(
        "init_twist",
        "run",
        "init_twist",
        float,
        0.0,
        "rad per joint",
        "initial twist",
        "initial twist per joint",
        -3.14,
        3.14,
        degrees=True,
        metavar="DEG",
    ),
    Parameter(
        "wall_distance",
        "run",
        "wall_distance",
        float,
        None,
        "bead diameters",
        "wall distance d_cm",
        "initial centre-of-mass distance from the wall",
        0.0,
        None,
        low_open=True,
        metavar="D",
        default_words="half the fiber length",
        doc="at most H",
        app=_ctl(
            setting="wall_distance",
            handle="wall_distance",
            widget="slider",
            label="start distance from the wall (d_cm)",
            words="wall distance (d_cm)",
            hint="how far the fiber's centre starts from the wall, in bead diameters (restarts)",
            live=False,
            position=3,
            low=0.6,
            high=24.0,
            step=0.1,
            default=9.0,
        ),
    ),
    Parameter(
        "periods",
        "run",
        "periods",
        float,
        None,
        "rigid periods",
        "duration in periods",
        "duration in rigid Jeffery periods of this fiber at the local shear rate (shear "
        "and parabolic flow only; always the free-draining rigid period, also with rpy)",
        0.0,
        1e6,
        low_open=True,
        metavar="P",
        default_words=f"{DEFAULT_PERIODS:g} unless --time is given",
        doc="the rigid chain with rpy turns more slowly (85.11 against 80.53 for the "
        "standard fiber): give --periods 2.2 or more for two full periods",
    ),
    Parameter(
        "time",
        "run",
        "time",
        float,
        None,
        "1/shear rate",
        "duration in time units",
        "duration in 1/shear rate (the strain; required for the linear flows)",
        0.0,
        1e9,
        low_open=True,
        metavar="T",
        default_words="none",
    ),
    Parameter(
        "method",
        "run",
        "method",
        str,
        "auto",
        "",
        "integrator",
        "integrator (docs/INTEGRATORS.md)",
        metavar="M",
    ),
    Parameter(
        "dt",
        "run",
        "dt",
        float,
        None,
        "time units",
        "time step",
        "fixed step (euler, rk4: required there) or first trial step",
        0.0,
        1e3,
        low_open=True,
        metavar="DT",
        default_words="none",
    ),
    Parameter(
        "rtol",
        "run",
        "rtol",
        float,
        DEFAULT_RTOL,
        "",
        "relative tolerance",
        "relative tolerance of adaptive methods",
        0.0,
        0.1,
        low_open=True,
        metavar="R",
    ),
    Parameter(
        "atol",
        "run",
        "atol",
        float,
        None,
        "",
        "absolute tolerance",
        "absolute tolerance of adaptive methods",
        0.0,
        0.1,
        low_open=True,
        metavar="A",
        default_words="rtol/100",
    ),
    Parameter(
        "save_every",
        "run",
        "save_every",
        float,
        None,
        "time units",
        "time between saved frames",
        "time between saved frames",
        0.0,
        1e9,
        low_open=True,
        metavar="T",
        default_words="a rigid period / 100",
    ),
    Parameter(
        "check_stability",
        "run",
        "check_stability",
        bool,
        True,
        "",
        "stability check at start",
        "refuse a fixed explicit step beyond the stability estimate",
        cli=False,
    ),
    Parameter(
        "elastoviscous_number",
        "run",
        "elastoviscous_number",
        float,
        None,
        "",
        "elasto-viscous number mu_bar",
        "sets k_b* from mu_bar = 8 pi eta gammadot L^4/(B c), B = k_b* l, L = N l, "
        "c = -ln(eps^2 e), eps = d/L (not with --bending-stiffness)",
        0.0,
        1e9,
        low_open=True,
        metavar="MU",
        default_words="none: --bending-stiffness sets k_b*",
        doc="the summary's mu_bar is this number (docs/MODEL.md, fibersim.model.elastoviscous)",
    ),
)
"""Every flat parameter, in the order of the sweeps' table columns."""

BY_NAME: dict[str, Parameter] = {p.name: p for p in TABLE}
"""Flat name -> its declaration."""


def default(name: str) -> Any:
    """The declared default of flat parameter ``name`` (model units)."""
    return BY_NAME[name].default


def app_controls() -> list[Parameter]:
    """The parameters the app controls, live ones first, each folder in ``position`` order."""
    with_app = [p for p in TABLE if p.app is not None]
    return sorted(with_app, key=lambda p: (not p.app.live, p.app.position))  # type: ignore[union-attr]


def app_default(p: Parameter) -> Any:
    """The app's start value of ``p`` (in the app's unit: degrees for angles)."""
    assert p.app is not None
    if p.app.default is not None:
        return p.app.default
    return p.cli_default()


MARK_BEGIN = "<!-- parameters: begin (generated by fibersim.parameters.markdown_table) -->"
MARK_END = "<!-- parameters: end -->"


def markdown_table(method_choices: tuple[str, ...] = ()) -> str:
    """The options of ``fibersim simulate`` that set parameters, as a Markdown table.

    ``method_choices`` are the names ``--method`` takes (the registry's, from a layer that
    knows it). The block between ``MARK_BEGIN`` and ``MARK_END`` in docs/CLI.md is this text.
    """
    lines = ["| option | parameter | meaning | valid | default |", "|---|---|---|---|---|"]
    for p in TABLE:
        if not p.cli:
            continue
        if p.type is bool:
            option = f"`{p.flag} / --no-{p.flag[2:]}`"
        elif p.name == "kappa1":
            option = "`--kappa K1 K2`"
        elif p.name == "kappa2":
            continue
        elif p.choices:
            option = f"`{p.flag} {{{','.join(p.choices)}}}`"
        else:
            option = f"`{p.flag} {p.metavar}`"
        name = "`kappa1`, `kappa2`" if p.name == "kappa1" else f"`{p.name}`"
        if p.name == "method" and method_choices:
            valid = "one of " + ", ".join(method_choices)
        else:
            valid = p.range_words(degrees=True)
            if p.degrees:
                valid += " degrees"
        meaning = p.hint + (f"; {p.doc}" if p.doc else "")
        if p.name == "kappa1":
            meaning = "rod extensions kappa1 (ball end) and kappa2 (socket end)"
        default = p.default_text(degrees=True)
        if p.name == "kappa1":
            default = f"{p.default:g} {BY_NAME['kappa2'].default:g}"
        lines.append(f"| {option} | {name} | {meaning} | {valid.strip()} | {default} |")
    return "\n".join(lines) + "\n"


__all__ = [
    "ATOL_PER_RTOL",
    "BY_NAME",
    "C0_MAPPINGS",
    "DEFAULT_PERIODS",
    "DEFAULT_RTOL",
    "DEFAULT_WALL_ROUGHNESS",
    "FLOWS",
    "HYDRODYNAMICS",
    "INITIAL_KINDS",
    "SECTIONS",
    "TABLE",
    "TWIST_DEFINITIONS",
    "AppControl",
    "Parameter",
    "app_controls",
    "app_default",
    "default",
    "markdown_table",
]
