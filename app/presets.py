"""The app's settings record and the paper's example cases as presets.

``AppSettings`` is everything the GUI controls: it is frozen, so a change is a
new record, and the simulation thread compares old and new to decide whether the
change applies live (``LIVE_FIELDS``) or needs a restart (``RESTART_FIELDS``).
All quantities are dimensionless (bead diameters, inverse shear rates).

Each control is declared once, as the ``app`` entry of its parameter in
``fibersim.parameters.TABLE`` (range, start value, label, hint, live or restart); the
ranges, the live/restart split, the refusal words and the settings' start values here are
views of it. Adding a control: its entry there, one typed field of ``AppSettings`` here,
and a test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

from fibersim.model import initial
from fibersim.parameters import HYDRODYNAMICS, Parameter, app_controls, app_default
from fibersim.params import FiberParams, ModelParams, default_channel_height, model_params_from_flat
from fibersim.science.orbits import fmt_orbit
from fibersim.simulate import RunConfig
from fibersim.studies.cases import (
    CURVED_BOW_CASE,
    CURVED_OUT_OF_PLANE_CASE,
    U_TURN_CASE,
)

SPEEDS: dict[str, float] = {
    "x1/8": 0.125,
    "x1/4": 0.25,
    "x1/2": 0.5,
    "x1": 1.0,
    "x2": 2.0,
    "x4": 4.0,
    "x8": 8.0,
}
"""Speed presets: multiples of ``BASE_RATE``."""

BASE_RATE = 8.0
"""Simulated time (inverse shear rates = strain in simple shear) per wall second at x1.

The standard fiber (N = 15) has a rigid Jeffery period of about 80 strain units, so
x1 shows one period in about 10 s and x8 in about 1.25 s."""

CONTROLS: dict[str, Parameter] = {p.app.setting: p for p in app_controls()}  # type: ignore[union-attr]
"""``AppSettings`` field -> its parameter, whose ``app`` entry declares the control (range,
label, hint, live or restart; ``fibersim.parameters.TABLE``). Live controls first."""

FLOW_KINDS = tuple(value for _, value in CONTROLS["flow"].app.choices)  # type: ignore[union-attr]
EXTENSION_FLOWS = ("planar-extension", "uniaxial-extension")
"""The flows without rotation: no Jeffery period, their own start and pace (docs/APP.md).
The general ``linear`` flow (nine numbers) is for the command line and Python only."""
EXTENSION_BASE_RATE = 1.0
"""Strain per wall second at x1 in the extensional flows: growth and alignment take a few
strain units there (rates ~1-3), not the ~80 of a Jeffery period, so x1 shows them in
seconds."""
EXTENSION_START_BEND_DEG = 0.2
"""The extensional flows' start: a straight fiber along the compressional axis Y, bent this
much per joint into a symmetric C in the XY plane (the imperfection that seeds buckling;
the chord stays on Y, so only round-off tilts it towards the stretching axis X)."""

GUI_RANGES: dict[str, tuple[float, float]] = {
    name: (c.low, c.high)
    for name, p in CONTROLS.items()
    if (c := p.app) is not None and c.low is not None and c.high is not None
}
"""What the app offers (the controls' ranges, from ``fibersim.parameters.TABLE``). A typed
value outside is refused with a message, never clamped in silence; fibersim's own checks
apply on top."""
RANGE_WORDS: dict[str, str] = {name: p.app.words for name, p in CONTROLS.items()}  # type: ignore[union-attr]
"""How a refusal names each setting."""

CHANNEL_MARGIN = 1.2
"""With the wall, the channel is at least this many fiber lengths high (it grows for long
fibers: fibersim needs ``H`` above the fiber length)."""

RESTART_FIELDS = tuple(n for n, p in CONTROLS.items() if not p.app.live)  # type: ignore[union-attr]
"""Changing any of these restarts the fiber from its initial condition."""
LIVE_FIELDS = tuple(n for n, p in CONTROLS.items() if p.app.live)  # type: ignore[union-attr]
"""Changing any of these keeps the state and swaps the model (``Stepper.replace_model``)."""
NUMBER_FIELDS = tuple(n for n, p in CONTROLS.items() if p.type is float)
"""Settings taken as numbers (text from the GUI, "inf" or "0.5", is accepted)."""


def _start(setting: str) -> Any:
    """The app's start value of ``setting`` (declared in ``fibersim.parameters.TABLE``)."""
    return app_default(CONTROLS[setting])


@dataclass(frozen=True)
class AppSettings:
    """What the controls set.

    Parameters
    ----------
    beads : int
        Number of beads ``N``, 2 to 60 in the app (``GUI_RANGES``; fibersim takes 2000).
    bending_stiffness : float
        ``k_b*`` (> 0).
    twist_ratio : float
        ``k_t*/k_b*`` (>= 0).
    orbit_constant : float
        Initial orbit constant ``C0`` in [0, inf].
    flow : {"shear", "parabolic", "planar-extension", "uniaxial-extension"}
        The extensional flows start the fiber along the compressional axis Y
        (``EXTENSION_START_BEND_DEG``), not on orbit ``orbit_constant``, and refuse the wall.
    wall : bool
        Lower wall at ``y = -H/2`` with repulsion and wall hydrodynamics.
    wall_distance : float
        Initial centre-of-mass distance from the wall (used with the wall on).
    wall_shift : float
        ``delta_shift`` of the wall repulsion (>= 0).
    speed : float
        Multiple of ``BASE_RATE``.
    curvature : float
        The fiber's permanent curvature (imperfection) [degrees per joint], bent towards the
        flow gradient (``FiberParams.intrinsic_curvature``; 0: perfectly straight).
    hydrodynamics : {"free-draining", "rpy"}
        Bead-bead hydrodynamic interactions (``ModelParams.hydrodynamics``); ``rpy`` is
        refused with the wall on (fibersim's own check).
    """

    # one typed field per control; its start value, range and words are in
    # fibersim.parameters.TABLE (a test checks that the fields and the table agree)
    beads: int = _start("beads")
    bending_stiffness: float = _start("bending_stiffness")
    twist_ratio: float = _start("twist_ratio")
    orbit_constant: float = _start("orbit_constant")
    flow: str = _start("flow")
    wall: bool = _start("wall")
    wall_distance: float = _start("wall_distance")
    wall_shift: float = _start("wall_shift")
    speed: float = 1.0  # the viewer's, not a parameter
    curvature: float = _start("curvature")
    hydrodynamics: str = _start("hydrodynamics")

    def __post_init__(self) -> None:
        for name in NUMBER_FIELDS:
            value = getattr(self, name)
            try:  # text from the GUI ("inf", "0.5") is accepted; ranges are checked below
                number = float(value.strip() if isinstance(value, str) else value)
            except (TypeError, ValueError):
                raise ValueError(f"{name} must be a number, got {value!r}") from None
            object.__setattr__(self, name, number)
        if not isinstance(self.wall, bool):
            raise ValueError(f"wall must be True or False, got {self.wall!r}")
        if self.flow not in FLOW_KINDS:
            raise ValueError(f"flow must be one of {FLOW_KINDS}, got {self.flow!r}")
        if self.hydrodynamics not in HYDRODYNAMICS:
            raise ValueError(
                f"hydrodynamics must be one of {HYDRODYNAMICS}, got {self.hydrodynamics!r}"
            )
        if not isinstance(self.beads, int) or isinstance(self.beads, bool):
            raise ValueError(f"beads must be an integer, got {self.beads!r}")
        refused = self.out_of_range(["beads"])  # one range: the slider's (GUI_RANGES)
        if refused is not None:
            raise ValueError(refused)
        if not (isinstance(self.speed, (int, float)) and 0 < self.speed <= 64):
            raise ValueError(f"speed must be in (0, 64], got {self.speed!r}")
        # the remaining checks (ranges, the fiber clearing the wall) are fibersim's own
        self.run_config()

    def channel_height(self) -> float:
        """The paper's ``H`` (25, 50 with the wall); with the wall it grows in steps of 10
        to ``CHANNEL_MARGIN`` fiber lengths, so a long fiber fits between the walls."""
        height = default_channel_height(self.wall)
        if self.wall:
            length = FiberParams(beads=self.beads).length
            height = max(height, 10.0 * math.ceil(CHANNEL_MARGIN * length / 10.0))
        return height

    def channel_grown(self) -> bool:
        return self.channel_height() > default_channel_height(self.wall)

    def out_of_range(self, names: list[str] | None = None) -> str | None:
        """A plain message if a field (of ``names``, default all) is outside
        ``GUI_RANGES``, else None."""
        for name in names or list(GUI_RANGES):
            lo, hi = GUI_RANGES[name]
            value = getattr(self, name)
            if not lo <= value <= hi:
                return (
                    f"{RANGE_WORDS[name]} must be between {lo:g} and {hi:g} in this app; "
                    f"{value:g} was refused"
                )
        return None

    def model_params(self, started_curved: bool | None = None) -> ModelParams:
        """The model; ``started_curved`` says whether the running fiber was started with a
        curvature (default: this record's), which sets the azimuth that bends it towards +Y
        (``initial.azimuth_towards_gradient``) when the curvature changes live."""
        curved = self.curvature > 0 if started_curved is None else started_curved
        flat = {
            p.name: math.radians(getattr(self, setting))
            if p.degrees  # degrees here
            else getattr(self, setting)
            for setting, p in CONTROLS.items()
            if p.section != "run"
        }
        flat.update(
            curvature_azimuth=initial.azimuth_towards_gradient(curved),
            channel_height=self.channel_height(),
            wall_hydrodynamics=True,
        )
        return model_params_from_flat(flat)

    @property
    def extension(self) -> bool:
        """Whether the flow is extensional (no rotation, ``EXTENSION_FLOWS``)."""
        return self.flow in EXTENSION_FLOWS

    def run_config(self) -> RunConfig:
        """The validated run this settings record starts (duration is irrelevant here)."""
        if self.extension:
            bend = math.radians(EXTENSION_START_BEND_DEG)
            # the arc turns from its first rod towards -X: start that rod at half the total
            # turn on the +X side of Y, so that the chord lies along Y (phi0 is from Y to X)
            return RunConfig(
                model=self.model_params(),
                initial="angles",
                theta0=0.5 * math.pi,
                phi0=0.5 * (self.beads - 1) * bend,
                init_bend=bend,
                time=1.0,
            )
        return RunConfig(
            model=self.model_params(),
            orbit_constant=self.orbit_constant,
            wall_distance=self.wall_distance if self.wall else None,
            periods=1.0,
        )

    def changed_fields(self, other: AppSettings) -> list[str]:
        return [f.name for f in fields(self) if getattr(self, f.name) != getattr(other, f.name)]

    def needs_restart(self, other: AppSettings) -> bool:
        return any(name in RESTART_FIELDS for name in self.changed_fields(other))

    def with_changes(self, **changes: Any) -> AppSettings:
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(
                f"unknown setting(s) {sorted(unknown)}; valid: {[f.name for f in fields(self)]}"
            )
        return replace(self, **changes)


BUCKLING_PRESET = (
    "buckling in compression (classroom): planar extension, k_b*=500, below the critical 1764"
)
STRAIGHT_COMPRESSION_PRESET = (
    "no buckling in compression: planar extension, k_b*=2500, above the critical 1764"
)
U_TURN_PRESET = "U-turn (a slightly curved fiber: k_b*=50, C0=inf, 0.5 deg per joint)"
CURVED_BOW_PRESET = "springy bow of a curved fiber (k_b*=500, C0=inf, 2 deg per joint)"
U_TURN_OUT_OF_PLANE_PRESET = (
    "U-turn out of the shear plane (a slightly curved fiber: k_b*=50, C0=0.5, 0.5 deg per joint)"
)
SPRINGY_PRESET = "springy rotation (k_b*=130, C0=inf)"
S_TURN_PRESET = "S-turn (k_b*=20, C0=inf)"
S_LOOP_PRESET = "S-loop turn, at the paper's U-turn case (k_b*=50, C0=0.5)"
RIGID_SPIN_PRESET = "flexible spin-rotation, the paper's case (k_b*=70, C0=0.1): rigid here"

PRESETS: dict[str, AppSettings] = {
    "rigid Jeffery orbit (k_b*=2500, C0=1)": AppSettings(
        bending_stiffness=2500.0, orbit_constant=1.0
    ),
    SPRINGY_PRESET: AppSettings(bending_stiffness=130.0, orbit_constant=math.inf),
    S_TURN_PRESET: AppSettings(bending_stiffness=20.0, orbit_constant=math.inf),
    S_LOOP_PRESET: AppSettings(bending_stiffness=50.0, orbit_constant=0.5),
    RIGID_SPIN_PRESET: AppSettings(bending_stiffness=70.0, orbit_constant=0.1),
    "pole-vault near a wall (k_b*=2500, C0=inf, d_cm=4.5)": AppSettings(
        bending_stiffness=2500.0,
        orbit_constant=math.inf,
        wall=True,
        wall_distance=4.5,
        wall_shift=0.05,
    ),
    U_TURN_PRESET: AppSettings(
        bending_stiffness=U_TURN_CASE["bending_stiffness"],
        orbit_constant=U_TURN_CASE["orbit_constant"],
        curvature=round(math.degrees(U_TURN_CASE["intrinsic_curvature"]), 6),
    ),
    U_TURN_OUT_OF_PLANE_PRESET: AppSettings(
        bending_stiffness=CURVED_OUT_OF_PLANE_CASE["bending_stiffness"],
        orbit_constant=CURVED_OUT_OF_PLANE_CASE["orbit_constant"],
        # the U-turn's 0.5 deg per joint, not the study's 0.1: at 0.1 the bend's
        # one-sidedness falls to 0.58 in some periods, near the 0.4 cut (docs/CLASSIFY.md)
        curvature=round(math.degrees(U_TURN_CASE["intrinsic_curvature"]), 6),
    ),
    CURVED_BOW_PRESET: AppSettings(
        bending_stiffness=CURVED_BOW_CASE["bending_stiffness"],
        orbit_constant=CURVED_BOW_CASE["orbit_constant"],
        curvature=round(math.degrees(CURVED_BOW_CASE["intrinsic_curvature"]), 6),
    ),
    BUCKLING_PRESET: AppSettings(bending_stiffness=500.0, flow="planar-extension"),
    STRAIGHT_COMPRESSION_PRESET: AppSettings(bending_stiffness=2500.0, flow="planar-extension"),
}
"""The examples, N = 15, kappas 0.1, ``k_t*/k_b* = 2/3``. Each shows its class in every
period after the first over 15 periods, with the app's own integrator and per-period classes
(``fibersim.science.periods``; tests/test_eye.py, margins from every cut in docs/APP.md);
a name says what the motion is where it is not the paper's class at the paper's setting.
The paper's springy case (k_b* = 70, C0 = inf) turns its ends 130 degrees, an S-turn by the
90-degree cut, so the springy example is k_b* = 130 (ends turn at most 41 degrees). At the
paper's U-turn case (50, 0.5) a straight fiber S-loops for 15 periods and more (no
perfectly straight fiber U-turns, docs/VALIDATION.md); the paper's S-loop case (10, 0.5) and
the former "as this model shows it" S-loop (10, 0.2) and spin-rotation (20, 0.1) change class
within 15 periods (they drift) and are no examples. A slightly curved fiber U-turns
(``fibersim.studies.cases``): the U-turn presets (3B) and a curved springy bow (3A). The two
compression presets start a straight fiber along the compressional axis of planar extension
(``EXTENSION_START_BEND_DEG``): below the critical ``k_b*/rate = 1764`` of N = 15
(``fibersim modes --flow planar-extension``, docs/VALIDATION.md) it buckles into a C, above
it stays straight; either way round-off tilts it after ~15 strain units and the stretching
axis X takes it over. The pole-vault starts at ``d_cm`` = half of ``a_r/2`` from the wall
with ``H = 50`` and ``delta_shift = 0.05`` (the paper's third wall treatment)."""


EXAMPLE_CLASSES: dict[str, str] = {
    "rigid Jeffery orbit (k_b*=2500, C0=1)": "rigid",
    SPRINGY_PRESET: "3A",
    S_TURN_PRESET: "3C1",
    S_LOOP_PRESET: "3C2",
    RIGID_SPIN_PRESET: "rigid",
    "pole-vault near a wall (k_b*=2500, C0=inf, d_cm=4.5)": "rigid",
    U_TURN_PRESET: "3B",
    U_TURN_OUT_OF_PLANE_PRESET: "3B",
    CURVED_BOW_PRESET: "3A",
}
"""The class each example in shear shows in every period after the first (tested over 15
periods, tests/test_eye.py). The compression presets have none: nothing turns there."""


def watched_cases() -> list[tuple[str, AppSettings, str]]:
    """(name, settings, class) of every example in shear and every exercise case, each
    distinct setting once (the pool shares most with the examples; an exercise case's class
    must be its example's): what the 15-period test and ``benchmarks/eye_periods.py`` run."""
    out, seen = [], set()
    for name, code in EXAMPLE_CLASSES.items():
        out.append((name, PRESETS[name], code))
        seen.add(PRESETS[name])
    for case in EXERCISE_POOL:
        if case.settings not in seen:
            out.append(
                (
                    f"exercise {case.answer}: {describe_settings(case.settings)}",
                    case.settings,
                    case.answer,
                )
            )
            seen.add(case.settings)
        elif EXAMPLE_CLASSES[matching_preset(case.settings) or ""] != case.answer:
            raise ValueError(f"exercise case {case} disagrees with its example's class")
    return out


def matching_preset(s: AppSettings) -> str | None:
    """The name of the preset whose values ``s`` has (the speed is the viewer's)."""
    for name, preset in PRESETS.items():
        if preset.with_changes(speed=s.speed) == s:
            return name
    return None


def describe_settings(s: AppSettings) -> str:
    """The parameters in one line, for titles and file headers."""
    c0 = fmt_orbit(s.orbit_constant)
    wall = (
        f"wall on (d_cm = {s.wall_distance:g}, H = {s.channel_height():g})" if s.wall else "no wall"
    )
    curved = f", curved {s.curvature:g} deg per joint" if s.curvature else ""
    return (
        f"k_b* = {s.bending_stiffness:g}, C0 = {c0}, N = {s.beads}, "
        f"k_t*/k_b* = {s.twist_ratio:.3g}, {s.flow} flow, {wall}{curved}"
    )


GALLERY_PRESETS: dict[str, str] = {
    "springy_rotation": SPRINGY_PRESET,
    "s_turn": S_TURN_PRESET,
    "u_turn": U_TURN_PRESET,
    "s_loop_turn": S_LOOP_PRESET,
}
"""File stem -> preset name of the flexible classes in the gallery: the examples whose class
holds over 15 periods (tests/test_eye.py). No flexible spin-rotation: in this model it drifts
towards Z and its bend falls below the 2-degree rigid cut within ~15 periods (docs/APP.md)."""

GALLERY_PERIODS: dict[str, float] = {}
"""Rigid periods simulated before the recorded last two, where a class needs time to show
(none does now: every gallery class holds from the second period); others 3."""


@dataclass(frozen=True)
class ExerciseCase:
    """One case of the "Name that motion" exercise.

    Parameters
    ----------
    answer : str
        The class this case shows, as ``fibersim.science.classify`` labels it (``rigid``, ``2``,
        ``3A``, ``3B``, ``3C1``, ``3C2``).
    settings : AppSettings
        Its parameters (hidden until the answer is revealed).
    warmup_periods : float
        Rigid periods run before the student sees it, where the class needs time to show.
    look_for : str
        What gives the class away, shown with the answer.
    """

    answer: str
    settings: AppSettings
    warmup_periods: float
    look_for: str


EXERCISE_POOL: tuple[ExerciseCase, ...] = (
    ExerciseCase(
        "rigid",
        AppSettings(bending_stiffness=2500.0, orbit_constant=1.0),
        0.0,
        "the fiber stays straight; its tip traces Jeffery's closed loop",
    ),
    ExerciseCase(
        "rigid",
        AppSettings(bending_stiffness=2500.0, orbit_constant=math.inf),
        0.0,
        "straight all the time, tumbling end over end in the flow plane",
    ),
    ExerciseCase(
        "3A",
        PRESETS[SPRINGY_PRESET],
        0.0,
        "it bows only a little while it flips, like a leaf spring: its ends never hook over",
    ),
    ExerciseCase(
        "3C1",
        PRESETS[S_TURN_PRESET],
        0.0,
        "a clear S while it flips, in the flow plane, straight again afterwards",
    ),
    ExerciseCase(
        "3C2",
        PRESETS[S_LOOP_PRESET],
        0.0,
        "an S whose bend leaves the flow plane: seen along the flow it curls into a loop",
    ),
    ExerciseCase(
        "3B",
        PRESETS[U_TURN_PRESET],
        0.0,
        "one bend, all to one side: the leading end hooks over into a U that rolls along the "
        "fiber to the other end",
    ),
)
"""The exercise's cases: each holds its class in every period after the first over 15
periods with the app's own integrator and classes (tests/test_eye.py). Flexible
spin-rotation (2) is not in the pool: in this model its bend fades below the rigid cut
within ~15 periods (docs/APP.md)."""


def exercise_choices(pool: tuple[ExerciseCase, ...] = EXERCISE_POOL) -> tuple[str, ...]:
    """The classes a student chooses from: those the pool has, in the paper's order."""
    order = ("rigid", "1", "2", "3A", "3B", "3C1", "3C2")
    codes = {case.answer for case in pool}
    return tuple(c for c in order if c in codes) + tuple(sorted(codes - set(order)))
