"""What the eye sees, in the app: the class of each completed period, its measures, the
row of the last periods' classes, the period count and the paper's snapshot strip.

``ClassView`` is fed the simulation's saved frames (``feed``, from ``Simulation.class_label``)
and keeps a ``fibersim.science.periods.PeriodTracker``: flips are counted from the end-to-end
vector's turn in the XY plane, a period is two flips, and each completed period gets a class
from measures a student can check on screen (docs/CLASSIFY.md, "What the eye sees"). The
headline is the class that holds over the last ``RECENT_PERIODS`` periods, else "changing";
nothing is claimed before the first full period. The strip (YZ, XZ, XY projections of the
last completed half period, ``STRIP_SNAPSHOTS`` snapshots, time to the right) is drawn by
``fibersim.studies.strip`` (the drawing ``fibersim plot RUN.h5 --strip`` uses), after the
first flip and then once per completed period. ``StripPanel`` shows it in the *Orbit plots*
tab with a PNG download button (the only viser part here).
"""

from __future__ import annotations

import base64
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
import viser

from fibersim.science.classify import CLASS_NAMES
from fibersim.science.periods import (
    CHANGING,
    RECENT_PERIODS,
    SPINNING,
    PeriodClass,
    PeriodTracker,
    describe_measures,
    strip_frames,
)
from fibersim.studies.strip import StripFigure

ROW_PERIODS = 8
"""Classes shown in the row of the last periods ("3B 3B 3B 3C2")."""
KEPT_PERIODS = 2 * ROW_PERIODS
"""Completed periods remembered (the row shows ``ROW_PERIODS``, the headline needs 3)."""
KEPT_RIGID_PERIODS = 4
"""Frames of the period in progress kept, in rigid periods: a period longer than this (none
of the examples: the pole-vault's is ~1.1) is classed on its last ``4`` rigid periods."""
STRIP_WIDTH_IN = 9.0
"""Width of the live strip [inches at 100 dpi]: 900 pixels, legible in the side panel."""


def headline_words(code: str | None, completed: int) -> str:
    """The class of motion line: ``"pure S-turn (3C1), over the last 3 periods"``."""
    if code is None:
        if completed == 0:
            return "watching the first full turn (no period completed yet)"
        return f"watching: {completed} of {RECENT_PERIODS} periods needed for a class"
    if code == CHANGING:
        return f"changing: the last {RECENT_PERIODS} periods differ"
    name = CLASS_NAMES.get(code, code)
    return f"{name} ({code}), the class of each of the last {RECENT_PERIODS} periods"


@dataclass(frozen=True)
class Strip:
    """One drawn strip: the PNG, the HTML that shows it, and what it shows."""

    png: bytes
    html: str
    caption: str


class ClassView:
    """The per-period classes of one simulation (reset on every restart).

    Parameters
    ----------
    rigid_period : float
        The rigid Jeffery period [time units]: a fiber with no flip over one of them is
        spinning about Z.
    frames_per_period : int
        Saved frames per rigid period (``app.sim.FRAMES_PER_PERIOD``).
    """

    def __init__(self, rigid_period: float, frames_per_period: int = 100) -> None:
        self.rigid_period = rigid_period
        # bounded: the frames of the period in progress (up to ``KEPT_RIGID_PERIODS`` rigid
        # periods of saved frames, ~40 kB at N = 15) and the last ``KEPT_PERIODS`` classes
        self.tracker = PeriodTracker(
            max_frames=KEPT_RIGID_PERIODS * frames_per_period, kept_periods=KEPT_PERIODS
        )
        self._fed_until = -np.inf
        self._lock = threading.Lock()
        self._strip: Strip | None = None
        self._figure: StripFigure | None = None
        self._strip_for: tuple[int, str] = (-1, "")  # the periods completed and title drawn

    def feed(self, frames: Iterable[tuple[Any, ...]], positions_of: Any) -> None:
        """Push the saved frames ``(t, strain, steps, y)`` newer than those already seen;
        ``positions_of(y)`` gives the (N, 3) bead centres of a state."""
        with self._lock:
            new = [f for f in frames if f[0] > self._fed_until]
            for f in new:
                self.tracker.push(f[0], positions_of(f[-1]))
                self._fed_until = f[0]

    # Words ---------------------------------------------------------------------------
    @property
    def completed(self) -> int:
        return self.tracker.completed

    @property
    def last(self) -> PeriodClass | None:
        return self.tracker.periods[-1] if self.tracker.periods else None

    def headline_code(self) -> str | None:
        return self.tracker.headline()

    def label(self) -> str:
        return headline_words(self.headline_code(), self.completed)

    def periods_text(self) -> str:
        """``"12"``, or ``"0 (spinning, no flips)"`` after a rigid period without a flip."""
        if self.tracker.spinning(self.rigid_period):
            return f"0 ({SPINNING})"
        return str(self.completed)

    def measures_text(self) -> str:
        """The last period's measures, or why there are none yet."""
        last = self.last
        if last is None:
            return "after the first full period"
        return f"period {last.index}: " + describe_measures(last.measures)

    def row_text(self) -> str:
        """The classes of the last ``ROW_PERIODS`` periods, oldest first."""
        labels = self.tracker.labels()[-ROW_PERIODS:]
        return " ".join(labels) if labels else "none yet"

    # The strip -----------------------------------------------------------------------
    def strip(self, title: str) -> Strip | None:
        """The strip of the last completed half period, drawn after the first flip and then
        once per completed period (~0.1 s of drawing)."""
        with self._lock:
            half = self.tracker.last_half
            count = self.tracker.completed
        if half is None:
            return None
        if self._strip is not None and self._strip_for == (count, title):
            return self._strip
        t0, t1 = float(half[0][0]), float(half[0][-1])
        caption = f"{title}\nlast half period t = {t0:.1f} to {t1:.1f}, time to the right"
        if self._figure is None:  # one figure per session, redrawn in place: no garbage
            self._figure = StripFigure(STRIP_WIDTH_IN)
        self._figure.draw(strip_frames(half), caption)
        png = self._figure.png()
        data = base64.b64encode(png).decode("ascii")
        html = (
            '<div class="fibersim-strip"><img alt="snapshot strip: YZ, XZ, XY projections of '
            f'the last half period" style="width:100%" src="data:image/png;base64,{data}"/></div>'
        )
        self._strip, self._strip_for = Strip(png, html, caption), (count, title)
        return self._strip


class StripPanel:
    """The strip in the GUI: a heading, the image (HTML) and a PNG download button."""

    def __init__(self, gui: viser.GuiApi) -> None:
        gui.add_markdown(
            "**Snapshot strip** of the last completed half period (one flip): the YZ, XZ "
            "and XY projections, time to the right, bead 1 red, as in the paper's "
            "Figs. 13-17. Redrawn after every period."
        )
        self.image = gui.add_html("<p><i>after the first half period</i></p>")
        self.button = gui.add_button(
            "Download the strip (PNG)",
            icon=viser.Icon.DOWNLOAD,
            hint="the snapshot strip as a picture, to hold beside the paper's figure",
        )
        self.button.on_click(self._on_download)
        self.current: Strip | None = None

    def show(self, strip: Strip | None) -> None:
        if strip is not None and strip is not self.current:
            self.current = strip
            self.image.content = strip.html

    def _on_download(self, event: viser.GuiEvent) -> None:
        self.download(event.client)

    def download(self, client: Any) -> str | None:
        """Send the strip's PNG to ``client``; its file name, or None without a strip."""
        if self.current is None or client is None:
            return None
        name = f"fibersim-strip-{time.strftime('%Y%m%d-%H%M%S')}.png"
        client.send_file_download(name, self.current.png, save_immediately=True)
        return name
