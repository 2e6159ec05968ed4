"""A headless viser client speaking viser 1.1.1's websocket protocol (tests, load benchmark).

It connects like a browser (subprotocol ``viser-v<version>``, one camera message, after
which the server counts it as connected and runs ``on_client_connect``), decodes every
window of messages the server sends (zstd-compressed msgpack followed by raw binary
buffers) and keeps what a test needs: the GUI elements by label, the latest values of
GUI and scene properties, and the arrival times of fiber frames. It can change a
control or click a button as a browser does (``GuiUpdateMessage``), and, as a browser
does once it has applied them, reports the camera poses the server sets.

Only for 127.0.0.1: a bounded number of these, each with a bounded lifetime.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import msgspec.msgpack
import numpy as np
import viser
import websockets.sync.client
import zstandard
from websockets.typing import Subprotocol

FIBER_NODE = "/fiber/beads"

CAMERA_MESSAGES = {
    "SetCameraPositionMessage": ("position", "position"),
    "SetCameraLookAtMessage": ("look_at", "look_at"),
    "SetCameraUpDirectionMessage": ("up_direction", "position"),
}
"""Server messages that set the camera: the camera field each sets, and its key."""


class HeadlessClient:
    """One websocket connection to a viser server on this machine.

    Parameters
    ----------
    port : int
    width, height : int
        The viewport the camera message reports.
    echo_camera : bool
        Report a camera pose the server sets, as a browser does after applying the window
        of messages that carried it (False: a browser that has not drawn yet).
    """

    def __init__(
        self, port: int, width: int = 1280, height: int = 720, echo_camera: bool = True
    ) -> None:
        self.port = port
        self.echo_camera = echo_camera
        self.gui_by_label: dict[str, dict[str, Any]] = {}
        self.gui_by_uuid: dict[str, dict[str, Any]] = {}
        self.scene_props: dict[str, dict[str, Any]] = {}
        self.frame_times: list[float] = []
        self.bytes_received = 0
        self.windows = 0
        self.closed_reason = ""
        self._lock = threading.Lock()
        self._ws = websockets.sync.client.connect(
            f"ws://127.0.0.1:{port}",
            subprotocols=[Subprotocol(f"viser-v{viser.__version__}")],
            max_size=None,
            open_timeout=30,
            compression=None,
        )
        self._dctx = zstandard.ZstdDecompressor()
        self.camera: dict[str, Any] = {
            "type": "ViewerCameraMessage",
            "wxyz": (1.0, 0.0, 0.0, 0.0),
            "position": (0.0, 0.0, 30.0),
            "fov": 0.9,
            "near": 0.01,
            "far": 1000.0,
            "image_height": height,
            "image_width": width,
            "look_at": (0.0, 0.0, 0.0),
            "up_direction": (0.0, 1.0, 0.0),
        }
        self._send(self.camera)
        self._thread = threading.Thread(
            target=self._receive, daemon=True, name=f"headless-client-{port}"
        )
        self._thread.start()

    # Sending ---------------------------------------------------------------------------
    def _send(self, message: dict[str, Any]) -> None:
        self._ws.send(msgspec.msgpack.encode(message))

    def set_value(self, label: str, value: Any, enter: bool = True) -> None:
        """Change a GUI input as a browser does (a button click is ``True``); a box in a
        form (the app's exact boxes, ``app.controls.TypedBox``) is then finished with
        Enter (the form's submit), unless ``enter`` is False (still typing)."""
        uuid = self.uuid(label)
        self._send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}})
        container = self.gui_by_uuid.get(uuid, {}).get("container_uuid")
        form = self.gui_by_uuid.get(container or "", {})
        if enter and form.get("type") == "GuiFormMessage":
            self._send({"type": "GuiFormSubmitMessage", "uuid": container})

    def click(self, label: str) -> None:
        self.set_value(label, True)

    def report_camera(self) -> None:
        """Send the camera as it is now (a browser that has drawn the server's pose)."""
        self._send(dict(self.camera))

    def close(self) -> None:
        try:
            self._ws.close()
        finally:
            self._thread.join(5.0)

    # Reading ---------------------------------------------------------------------------
    def uuid(self, label: str) -> str:
        with self._lock:
            element = self.gui_by_label.get(label)
        if element is None:
            raise KeyError(f"no GUI element labelled {label!r}; have {sorted(self.gui_by_label)}")
        return element["uuid"]

    def gui_value(self, uuid: str, prop: str) -> Any:
        with self._lock:
            return self.gui_by_uuid.get(uuid, {}).get(prop)

    def texts(self) -> str:
        """Every markdown and HTML content shown, joined (what a reader sees, roughly)."""
        with self._lock:
            parts = [
                str(e.get("_markdown") or e.get("content") or "") for e in self.gui_by_uuid.values()
            ]
        return "\n".join(parts)

    def wait_for(self, condition: Any, timeout: float = 20.0, what: str = "") -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return
            time.sleep(0.02)
        raise TimeoutError(f"timed out after {timeout} s waiting for {what}")

    def frames_per_second(self, since: float) -> float:
        with self._lock:
            times = [t for t in self.frame_times if t >= since]
        return len(times) / max(time.perf_counter() - since, 1e-9)

    # The receiving thread ----------------------------------------------------------------
    def _receive(self) -> None:
        try:
            for raw in self._ws:
                assert isinstance(raw, bytes), "viser sends binary messages only"
                self._window(raw)
        except Exception as exc:  # the connection closed (server stop, our close)
            self.closed_reason = repr(exc)

    def _window(self, raw: bytes) -> None:
        now = time.perf_counter()
        n_inner = int.from_bytes(raw[0:8], "little")
        n_comp = int.from_bytes(raw[8:16], "little")
        inner = self._dctx.decompress(raw[16 : 16 + n_comp], max_output_size=n_inner)
        payload = msgspec.msgpack.decode(inner)
        offset = 16 + n_comp
        buffers = []
        for length in payload.get("binaryBufferLengths", ()):
            offset += (8 - offset % 8) % 8
            buffers.append(raw[offset : offset + length])
            offset += length
        with self._lock:
            self.bytes_received += len(raw)
            self.windows += 1
            posed = False
            for msg in payload["messages"]:
                posed |= self._apply(msg, buffers, now)
        if posed and self.echo_camera:
            self.report_camera()

    def _apply(self, msg: dict[str, Any], buffers: list[bytes], now: float) -> bool:
        """Apply one message; whether it set the camera."""
        kind = msg.get("type", "")
        camera_field = CAMERA_MESSAGES.get(kind)
        if camera_field is not None:
            field, key = camera_field
            self.camera[field] = tuple(msg[key])
            return True
        if kind.startswith("Gui") and "uuid" in msg and "props" in msg:
            element = {
                "uuid": msg["uuid"],
                "type": kind,
                "container_uuid": msg.get("container_uuid"),
                **msg["props"],
            }
            self.gui_by_uuid[msg["uuid"]] = element
            label = msg["props"].get("label")
            if label:
                self.gui_by_label[label] = element
        elif kind == "GuiUpdateMessage":
            element = self.gui_by_uuid.setdefault(msg["uuid"], {"uuid": msg["uuid"]})
            element.update(msg["updates"])
            if "label" in msg["updates"]:
                self.gui_by_label[msg["updates"]["label"]] = element
        elif kind == "GuiRemoveMessage":
            if (uuid := msg.get("uuid")) is not None:
                self.gui_by_uuid.pop(uuid, None)
        elif kind == "SceneNodeUpdateMessage":
            props = self.scene_props.setdefault(msg["name"], {})
            for key, value in msg["updates"].items():
                props[key] = _unpack(value, buffers)
            if msg["name"] == FIBER_NODE and "batched_positions" in msg["updates"]:
                self.frame_times.append(now)
        elif "name" in msg and "props" in msg:  # a scene node created
            self.scene_props[msg["name"]] = {
                k: _unpack(v, buffers) for k, v in msg["props"].items()
            }
            if msg["name"] == FIBER_NODE:
                self.frame_times.append(now)
        return False

    def fiber_positions(self) -> np.ndarray | None:
        with self._lock:
            value = self.scene_props.get(FIBER_NODE, {}).get("batched_positions")
        return None if value is None else np.asarray(value).reshape(-1, 3)


def _unpack(value: Any, buffers: list[bytes]) -> Any:
    if isinstance(value, dict) and "__binary_index" in value:
        return np.frombuffer(buffers[value["__binary_index"]], dtype=value["dtype"])
    return value
