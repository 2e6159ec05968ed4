"""Camera views that frame the scene: the fiber, the axes triad, the flow arrows, the sphere.

``view_pose`` is pure (tests check that every bead lands inside the image);
``apply_pose`` sets a viser client's camera in the order viser 1.1.1 needs: the
position first (viser moves ``look_at`` along with it), then ``look_at``, then the up
direction.
"""

from __future__ import annotations

import math

import numpy as np

from .scene import SPHERE_RADIUS, sphere_centre

VIEWS = ("X", "Y", "Z", "reset")
MARGIN = 1.15
"""Room around the content (15 %)."""
DEFAULT_FOV = 1.309
"""viser's default vertical field of view (75 degrees), used before a browser reports."""
DEFAULT_ASPECT = 16 / 9
_OBLIQUE = np.array([0.15, 0.25, 1.0]) / np.linalg.norm([0.15, 0.25, 1.0])


LABEL_ROOM = 4.0
"""Room each side of the sphere for its label, which is wider than the sphere (the label is
drawn at a fixed size on screen; on a tablet it was cut at the panel's edge)."""


def content_box(half_length: float, sphere_beside: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Corners of what the scene draws for a fiber of half length ``L`` (``app.scene``):
    the fiber within ``L`` of the origin, the axes triad at ``x = -L - 4``, the flow arrows
    at ``z = -L - 2``, the orientation sphere (``app.scene.sphere_centre``) with its label."""
    L = half_length
    lo = np.array([-L - 4.5, -L - 2.5, -L - 2.5])
    hi = np.array([L + 0.5, L + 2.0, L + 0.5])
    c = sphere_centre(L, sphere_beside)
    room = SPHERE_RADIUS + 0.5 + np.array([LABEL_ROOM, 1.0, LABEL_ROOM])
    return np.minimum(lo, c - room), np.maximum(hi, c + room)


def view_pose(
    axis: str, half_length: float, fov: float = DEFAULT_FOV, aspect: float = DEFAULT_ASPECT
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(position, look_at, up)`` of a camera looking along ``axis`` (``X``, ``Y``, ``Z``,
    or ``reset``: the oblique start view) that frames ``content_box(half_length)``.

    ``fov`` is the vertical field of view (radians), ``aspect`` width / height.
    """
    if axis not in VIEWS:
        raise ValueError(f"view must be one of {VIEWS}, got {axis!r}")
    lo, hi = content_box(half_length, sphere_beside=axis == "X")
    centre = 0.5 * (lo + hi)
    if axis == "reset":
        back = _OBLIQUE
        up = np.array([0.0, 1.0, 0.0])
    else:
        back = np.eye(3)["XYZ".index(axis)]
        up = np.array([0.0, 0.0, -1.0]) if axis == "Y" else np.array([0.0, 1.0, 0.0])
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    true_up = np.cross(back, right)
    corners = (
        np.array(
            [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
        - centre
    )
    half_w = np.max(np.abs(corners @ right))
    half_h = np.max(np.abs(corners @ true_up))
    depth = np.max(corners @ back)  # the part nearest the camera
    tan_v = math.tan(0.5 * fov)
    tan_h = tan_v * aspect
    distance = MARGIN * max(half_w / tan_h, half_h / tan_v) + depth
    return centre + distance * back, centre, up


def in_view(
    points: np.ndarray,
    position: np.ndarray,
    look_at: np.ndarray,
    up: np.ndarray,
    fov: float,
    aspect: float,
) -> np.ndarray:
    """For each point: inside the camera's image (in front, within both half-angles)."""
    forward = np.asarray(look_at, float) - np.asarray(position, float)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    rel = np.asarray(points, float) - position
    depth = rel @ forward
    tan_v = math.tan(0.5 * fov)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (
            (depth > 0)
            & (np.abs(rel @ right) <= depth * tan_v * aspect)
            & (np.abs(rel @ true_up) <= depth * tan_v)
        )


def client_lens(client) -> tuple[float, float]:
    """The client's vertical field of view and aspect (defaults before it reports)."""
    try:
        fov, aspect = float(client.camera.fov), float(client.camera.aspect)
    except Exception:  # no camera message yet
        return DEFAULT_FOV, DEFAULT_ASPECT
    if not (math.isfinite(fov) and fov > 0 and math.isfinite(aspect) and aspect > 0):
        return DEFAULT_FOV, DEFAULT_ASPECT
    return fov, aspect


def apply_pose(client, position: np.ndarray, look_at: np.ndarray, up: np.ndarray) -> None:
    """Set ``client``'s camera: position, then look_at (viser translates look_at with the
    position), then up."""
    with client.atomic():
        client.camera.position = tuple(float(v) for v in position)
        client.camera.look_at = tuple(float(v) for v in look_at)
        client.camera.up_direction = tuple(float(v) for v in up)
