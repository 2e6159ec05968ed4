"""The 3-D scene: beads, backbone, wall, flow arrows, axes and the orientation sphere.

Drawn in the frame that moves with the fiber's centre of mass (the fiber stays in
view while the flow carries it downstream): bead ``i`` is drawn at
``r_i - r_cm``, the wall at ``y = -H/2 - y_cm`` and the flow arrows show the
velocity relative to the centre of mass, ``U(y) - U(y_cm)``.

Works on any viser ``SceneApi``: the live server's and the scratch server that
records standalone HTML (``app.recording``). Node names are fixed and reused,
so memory stays flat; only a bead-count change re-adds the fiber nodes.
"""

from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from fibersim.model import flows, jeffery

from .panels import STATIC_DIR, bend_colors
from .presets import AppSettings

if TYPE_CHECKING:
    import viser

ICOSPHERE_ASSET = STATIC_DIR / "icosphere2.npz"
"""``trimesh.creation.icosphere(subdivisions=2, radius=1)``, saved (``write_icosphere_asset``):
importing trimesh (and the scipy modules it pulls in) costs ~1.4 s of CPU, a third of the
app's start; the test suite checks the file against trimesh."""


def write_icosphere_asset() -> None:
    """Regenerate ``ICOSPHERE_ASSET`` with trimesh."""
    import trimesh

    from fibersim.io.atomic import atomic_path

    mesh = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    with atomic_path(str(ICOSPHERE_ASSET), suffix=".npz") as tmp:
        np.savez_compressed(tmp, vertices=np.asarray(mesh.vertices), faces=np.asarray(mesh.faces))


@lru_cache(maxsize=1)
def _unit_icosphere() -> tuple[np.ndarray, np.ndarray]:
    with np.load(ICOSPHERE_ASSET) as data:
        return data["vertices"], data["faces"]


def icosphere(radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (162, 3) and faces (320, 3) of trimesh's subdivision-2 icosphere."""
    vertices, faces = _unit_icosphere()
    return radius * vertices, faces.copy()


AXIS_WORDS = {
    "shear": ("X flow", "Y gradient", "Z vorticity"),
    "parabolic": ("X flow", "Y gradient", "Z vorticity"),
    "planar-extension": ("X stretched", "Y squeezed", "Z unchanged"),
    "uniaxial-extension": ("X stretched", "Y squeezed", "Z squeezed"),
}
"""What the axes triad says in each flow (the extensions turn nothing: no vorticity)."""


def sphere_words(extension: bool) -> str:
    """The orientation sphere's label: a rigid rod's Jeffery orbit only where it turns."""
    # short: the label is drawn at a fixed size on screen, and on a phone a longer one ran
    # off the picture (the Help tab says what the red and blue lines are)
    if extension:
        return "red: fiber direction"
    return "red: fiber, blue: Jeffery"


def sphere_centre(half_length: float, beside: bool = False) -> np.ndarray:
    """Where the orientation sphere sits: past the fiber's +X end, or (``beside``, for the
    view along X, where that puts it in front of the fiber) past it along +Z."""
    offset = half_length + 3.0 + SPHERE_RADIUS
    return np.array([0.0, 0.0, offset]) if beside else np.array([offset, 0.0, 0.0])


TRAIL_POINTS = 240
"""End-to-end vectors kept for the trail on the orientation sphere (8 s at 30 Hz)."""
SPHERE_RADIUS = 3.0
FLOW_ARROWS = 9
FLOW_ARROW_SCALE = 0.35
"""Arrow length per unit of relative flow velocity (bead diameters per time unit)."""


class FiberScene:
    """Scene nodes of one fiber; ``build`` once (or on a bead-count change), ``update`` per frame.

    Parameters
    ----------
    scene : viser.SceneApi
    decorated : bool
        Build the axes, the orientation sphere and the flow arrows with the fiber (True),
        or only when ``decorate`` is called: a new visitor's browser compiles a shader for
        each kind of node on its first frame, so the fiber alone moves sooner (docs/APP.md,
        "Start-up").
    """

    def __init__(self, scene, decorated: bool = True) -> None:
        self.scene = scene
        self.decorated = decorated
        self.beads: viser.BatchedMeshHandle | None = None  # both set by ``build``
        self.backbone: viser.LineSegmentsHandle | None = None
        self.n_beads = 0
        self._ico = icosphere(0.5)
        self._trail = np.zeros((TRAIL_POINTS, 3))
        self._trail_len = 0
        self._flow_key: tuple | None = None
        self._orbit_key: tuple | None = None
        self.show_sphere = True
        self.half_length = 9.0
        self.sphere_beside = False
        """The sphere beside the fiber along +Z (looking along X) instead of along +X."""

    # Building ----------------------------------------------------------------
    def build(self, settings: AppSettings, positions: np.ndarray, r_cm: np.ndarray) -> None:
        """Add every node for ``settings`` (re-adding the fiber if the bead count changed)."""
        scene = self.scene
        fiber = settings.model_params().fiber
        self.half_length = 0.5 * fiber.length
        n = fiber.beads
        rel = positions - r_cm
        if n != self.n_beads:
            self.beads = scene.add_batched_meshes_simple(
                "/fiber/beads",
                self._ico[0],
                self._ico[1],
                batched_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)),
                batched_positions=rel,
                batched_colors=bend_colors(np.zeros(n)),
                lod="off",
                cast_shadow=False,
                receive_shadow=False,
            )
            self.backbone = scene.add_line_segments(
                "/fiber/backbone", self._segments(rel), (70, 70, 70), thickness=0.15
            )
            self.n_beads = n
        self._trail_len = 0
        L = self.half_length
        self.wall = scene.add_grid(
            "/wall",
            width=6 * L + 20,
            height=4 * L + 20,
            plane="xz",
            cell_size=2.0,
            section_size=10.0,
            plane_color=(150, 160, 175),
            plane_opacity=0.45,
            position=(0.0, -0.5 * settings.channel_height() - float(r_cm[1]), 0.0),
            visible=settings.wall,
        )
        if self.decorated:
            self._build_decorations(settings, r_cm)

    def decorate(self, settings: AppSettings, r_cm: np.ndarray) -> None:
        """Add the axes, the orientation sphere and the flow arrows (once)."""
        if not self.decorated:
            self._build_decorations(settings, r_cm)
            self.decorated = True  # last: the frame loop updates them from here on

    def _build_decorations(self, settings: AppSettings, r_cm: np.ndarray) -> None:
        L = self.half_length
        self._build_axes(L)
        self._build_sphere(L)
        self._flow_key = None  # so _update_flow labels the axes and the sphere
        self._orbit_key = None
        self._update_flow(settings, r_cm)

    def _build_axes(self, L: float) -> None:
        origin = np.array([-L - 4.0, -L - 2.0, 0.0])
        length = 3.5
        tips = origin + length * np.eye(3)
        points = np.stack([np.tile(origin, (3, 1)), tips], axis=1)
        self.scene.add_arrows(
            "/axes/arrows",
            points,
            np.array([[220, 50, 50], [50, 170, 50], [50, 90, 220]]),
            shaft_radius=0.08,
            head_radius=0.22,
            head_length=0.5,
        )
        self._axis_tips = tips  # labelled by _update_flow, which runs next

    def _label_axes(self, flow: str) -> None:
        for tip, text, name in zip(
            self._axis_tips, AXIS_WORDS.get(flow, AXIS_WORDS["shear"]), "xyz"
        ):
            self.scene.add_label(
                f"/axes/label_{name}", text, position=tuple(tip + 0.4), font_screen_scale=0.9
            )

    def _build_sphere(self, L: float) -> None:
        self.sphere_centre = sphere_centre(L, self.sphere_beside)
        c = self.sphere_centre
        vertices, faces = icosphere(SPHERE_RADIUS)
        self.sphere = self.scene.add_mesh_simple(
            "/orient/sphere",
            vertices,
            faces,
            color=(180, 180, 200),
            wireframe=True,
            opacity=0.25,
            position=tuple(c),
            visible=self.show_sphere,
        )
        self.trail = self.scene.add_line_segments(
            "/orient/trail",
            np.tile(c, (TRAIL_POINTS - 1, 2, 1)),
            (220, 60, 40),
            thickness=0.06,
            visible=self.show_sphere,
        )
        self.orbit = self.scene.add_line_segments(
            "/orient/jeffery",
            np.tile(c, (119, 2, 1)),
            (40, 120, 220),
            thickness=0.05,
            visible=self.show_sphere,
        )

    def _label_sphere(self, extension: bool) -> None:
        c = self.sphere_centre
        self._extension = extension
        self.sphere_label = self.scene.add_label(
            "/orient/label",
            sphere_words(extension),
            position=tuple(c + np.array([0.0, SPHERE_RADIUS + 1.0, 0.0])),
            font_screen_scale=0.7,
            visible=self.show_sphere,
        )
        self.orbit.visible = self.show_sphere and not extension

    @staticmethod
    def _segments(points: np.ndarray) -> np.ndarray:
        return np.stack([points[:-1], points[1:]], axis=1)

    # Per-frame updates --------------------------------------------------------
    def update_fiber(
        self, positions: np.ndarray, r_cm: np.ndarray, bead_bend: np.ndarray
    ) -> np.ndarray:
        """Move the beads and backbone; return the bead colours used."""
        if self.beads is None or self.backbone is None:
            raise RuntimeError("FiberScene.update_fiber needs build() first")
        rel = positions - r_cm
        colors = bend_colors(bead_bend)
        self.beads.batched_positions = rel
        self.beads.batched_colors = colors
        self.backbone.points = self._segments(rel)
        return colors

    def update_wall(self, settings: AppSettings, r_cm: np.ndarray) -> None:
        self.wall.visible = settings.wall
        if settings.wall:
            self.wall.position = (0.0, -0.5 * settings.channel_height() - float(r_cm[1]), 0.0)

    def update_flow(self, settings: AppSettings, r_cm: np.ndarray) -> None:
        """Flow arrows relative to the centre of mass (redrawn only when they change)."""
        if self.decorated:
            self._update_flow(settings, r_cm)

    def _update_flow(self, settings: AppSettings, r_cm: np.ndarray) -> None:
        key = (settings.flow, settings.channel_height(), round(float(r_cm[1]), 1))
        if key == self._flow_key:
            return
        if self._flow_key is None or self._flow_key[0] != settings.flow:
            self._label_axes(settings.flow)
            self._label_sphere(settings.extension)
        self._flow_key = key
        flow = settings.model_params().flow
        L = self.half_length
        if flow.linear:  # extension: U = G r about the centre, shown on a grid in the XY plane
            xs = np.linspace(-L, L, 5)
            base = np.array([(x, y, -L - 2.0) for x in xs for y in xs])
            rel = base.copy()
            rel[:, 2] = 0.0  # the flow in the plane of the fiber's start
            tip = base + FLOW_ARROW_SCALE * (rel @ flow.gradient.T) + 1e-3
            self.scene.add_arrows(
                "/flow/arrows",
                np.stack([base, tip], axis=1),
                (90, 140, 200),
                shaft_radius=0.06,
                head_radius=0.18,
                head_length=0.4,
            )
            self.scene.add_label(
                "/flow/label",
                f"flow relative to the fiber ({settings.flow})",
                position=(0.0, L + 1.0, -L - 2.0),
                font_screen_scale=0.7,
            )
            return
        heights = np.linspace(-L, L, FLOW_ARROWS)
        base = np.zeros((FLOW_ARROWS, 3))
        base[:, 1] = heights
        base[:, 2] = -L - 2.0
        lab = base + np.array([0.0, float(r_cm[1]), 0.0])
        u = flows.velocity(flow, lab)[:, 0] - flows.velocity(flow, r_cm[None, :])[0, 0]
        if settings.wall:  # no arrows inside the wall
            u[lab[:, 1] < -0.5 * settings.channel_height()] = 0.0
        tip = base.copy()
        tip[:, 0] += FLOW_ARROW_SCALE * u + 1e-3
        self.scene.add_arrows(
            "/flow/arrows",
            np.stack([base, tip], axis=1),
            (90, 140, 200),
            shaft_radius=0.06,
            head_radius=0.18,
            head_length=0.4,
        )
        self.scene.add_label(
            "/flow/label",
            f"flow relative to the fiber ({settings.flow})",
            position=(0.0, L + 1.0, -L - 2.0),
            font_screen_scale=0.7,
        )

    def update_orientation(self, p: np.ndarray, aspect_ratio: float, orbit_constant: float) -> None:
        """Trail of ``p`` on the sphere and Jeffery's rigid orbit for ``orbit_constant``."""
        if not self.show_sphere or not self.decorated:
            return
        c = self.sphere_centre
        if self._trail_len < TRAIL_POINTS:
            self._trail[self._trail_len] = p
            self._trail_len += 1
        else:
            self._trail[:-1] = self._trail[1:]
            self._trail[-1] = p
        pts = self._trail[: self._trail_len]
        if self._trail_len < TRAIL_POINTS:  # pad with the first point: fixed message shape
            pts = np.concatenate([np.tile(pts[:1], (TRAIL_POINTS - self._trail_len, 1)), pts])
        self.trail.points = self._segments(c + SPHERE_RADIUS * pts)
        key = (
            round(aspect_ratio, 3),
            round(orbit_constant, 3) if np.isfinite(orbit_constant) else "inf",
            bool(p[2] < 0),
        )
        if key != self._orbit_key and np.isfinite(aspect_ratio) and not np.isnan(orbit_constant):
            self._orbit_key = key
            t = np.linspace(0.0, jeffery.period(aspect_ratio), 120)
            orbit = jeffery.orientation(t, aspect_ratio, orbit_constant)
            if p[2] < 0:  # draw the orbit on the hemisphere the fiber is in
                orbit[:, 2] *= -1
            self.orbit.points = self._segments(c + SPHERE_RADIUS * 1.01 * orbit)

    def place_sphere(self, beside: bool) -> None:
        """Move the orientation sphere (``sphere_centre``); its trail starts again."""
        if beside == self.sphere_beside:
            return
        self.sphere_beside = beside
        if not self.decorated:  # built there when decorated
            return
        self.sphere_centre = sphere_centre(self.half_length, beside)
        c = self.sphere_centre
        self.sphere.position = tuple(c)
        self.sphere_label.position = tuple(c + np.array([0.0, SPHERE_RADIUS + 1.0, 0.0]))
        self._trail_len = 0
        self._orbit_key = None

    def set_sphere_visible(self, visible: bool) -> None:
        self.show_sphere = visible
        if not self.decorated:  # built with this visibility when decorated
            return
        for node in (self.sphere, self.trail, self.sphere_label):
            node.visible = visible
        self.orbit.visible = visible and not self._extension
        self._trail_len = 0
