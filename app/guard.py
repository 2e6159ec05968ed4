"""What one visitor may send: a rate limit on GUI updates, and one log line per bad message.

viser hands every ``GuiUpdateMessage`` a browser sends to the GUI's handler, which runs the
widget's callbacks in a shared thread pool. One visitor flooding a slider (20 000 updates in
0.3 s) therefore queued 20 000 callbacks that every other visitor's frames waited behind
(issue 28, item 12). ``UpdateGate`` sits where a client's messages arrive (its websocket
``recv``, before viser decodes them): each client has a token bucket of ``UPDATE_RATE``
updates per second (``UPDATE_BURST`` at once); an update beyond it is not dropped but
*coalesced*: the latest value per widget is kept and handed on when the bucket has a token
again, so a dragged slider still ends where the visitor left it. A visitor with more than
``FLOOD_LIMIT`` updates over the limit within ``FLOOD_WINDOW`` seconds (no browser sends
that) is disconnected: even held back, every message costs the server its receipt. A
message the handler cannot use (a string for a number, an unknown property, a dropdown value
that is none of its options) is logged as one line (at most one per ``LOG_INTERVAL``
seconds per client, with the count of the others), never a traceback per message (item 16).
"""

from __future__ import annotations

import asyncio
import inspect
import logging
import threading
import time
from collections import OrderedDict
from typing import Any

import msgspec
import viser
from viser import _messages

UPDATE_RATE = 30.0
"""GUI updates per second one visitor may send (a dragged slider sends ~10-30)."""
UPDATE_BURST = 60
"""GUI updates one visitor may send at once before the rate applies."""
FLOOD_LIMIT = 1000
"""Updates over the limit within ``FLOOD_WINDOW`` seconds after which a visitor is
disconnected: a browser never sends them (a dragged slider: ~30 a second), and even
held back each costs the server its receipt (on this loaded machine ~0.3 ms)."""
FLOOD_WINDOW = 10.0
LOG_INTERVAL = 10.0
"""Seconds between two log lines about one visitor's bad messages."""

log = logging.getLogger("fibersim.app")


class TokenBucket:
    """``rate`` tokens per second, at most ``burst`` saved (times in seconds)."""

    def __init__(self, rate: float, burst: float) -> None:
        if not rate > 0 or not burst >= 1:
            raise ValueError(f"rate must be > 0 and burst >= 1, got {rate}, {burst}")
        self.rate, self.burst = float(rate), float(burst)
        self.tokens = float(burst)
        self.stamp = time.monotonic()

    def _refill(self) -> None:
        now = time.monotonic()
        self.tokens = min(self.burst, self.tokens + (now - self.stamp) * self.rate)
        self.stamp = now

    def take(self) -> bool:
        """Take one token if there is one."""
        self._refill()
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        return False

    def wait_time(self) -> float:
        """Seconds until the next token."""
        self._refill()
        return max(0.0, (1.0 - self.tokens) / self.rate)


class _Head(msgspec.Struct):
    """The two fields of a client message the gate reads (the rest is skipped)."""

    type: str = ""
    uuid: str | None = None


_HEAD = msgspec.msgpack.Decoder(_Head)


def _gui_update_uuid(raw: Any) -> str | None:
    """The widget of a ``GuiUpdateMessage`` (None for any other message)."""
    if not isinstance(raw, (bytes, bytearray, memoryview)):
        return None
    try:
        head = _HEAD.decode(raw)
    except (msgspec.DecodeError, msgspec.ValidationError):
        return None  # viser's own decoder reports it
    return head.uuid if head.type == "GuiUpdateMessage" else None


class _Client:
    def __init__(self, rate: float, burst: float) -> None:
        self.bucket = TokenBucket(rate, burst)
        self.pending: OrderedDict[str, Any] = OrderedDict()  # uuid -> latest raw message
        self.bad_logged = -LOG_INTERVAL
        self.bad_since_log = 0
        self.window_start = time.monotonic()
        self.window_over = 0
        self.dropped = False

    def over_limit(self) -> bool:
        """Count one update over the limit; True when the flood limit is passed."""
        now = time.monotonic()
        if now - self.window_start > FLOOD_WINDOW:
            self.window_start, self.window_over = now, 0
        self.window_over += 1
        return self.window_over > FLOOD_LIMIT


class UpdateGate:
    """Per-client rate limit and error containment for viser's GUI update messages.

    The limit acts where a message arrives (the client's websocket ``recv``), before
    viser decodes it and creates its tasks, so an update over the limit costs a few
    microseconds; the error containment wraps the GUI's update handlers.

    Parameters
    ----------
    server : viser.ViserServer
        Its server-wide GUI handler is wrapped at once (``FiberApp``, presenter mode);
        a client's own GUI (per-tab sessions) and its connection by ``add_client``.
    rate, burst : float
        The token bucket of each client (``UPDATE_RATE``, ``UPDATE_BURST``).
    """

    def __init__(
        self, server: viser.ViserServer, rate: float = UPDATE_RATE, burst: float = UPDATE_BURST
    ) -> None:
        self.rate, self.burst = rate, burst
        self._server = server
        self._clients: dict[int, _Client] = {}
        self._lock = threading.Lock()
        self.passed = 0
        self.coalesced = 0
        self.disconnected = 0
        self.bad = 0
        self._wrap(server._websock_server._incoming_handlers)

    def _state(self, client_id: int) -> _Client:
        with self._lock:
            state = self._clients.get(client_id)
            if state is None:
                state = self._clients[client_id] = _Client(self.rate, self.burst)
            return state

    def add_client(self, client: viser.ClientHandle) -> None:
        """Gate ``client``'s connection and its own GUI (call it in
        ``on_client_connect``)."""
        self._wrap(client._websock_connection._incoming_handlers)
        # a private websockets connection, patched per instance: no declared type applies
        connection: Any = self._server._websock_server._live_connections.get(client.client_id)
        if connection is not None and not getattr(connection, "_fibersim_gated", False):
            connection.recv = self._gated_recv(
                connection, self._state(client.client_id), client.client_id
            )
            connection._fibersim_gated = True

    def remove_client(self, client_id: int) -> None:
        with self._lock:
            self._clients.pop(client_id, None)

    def _gated_recv(self, connection: Any, state: _Client, client_id: int) -> Any:
        """``recv`` that holds back GUI updates beyond the client's bucket: the latest one
        per widget is kept and handed on when a token is there again. Past
        ``FLOOD_LIMIT`` the connection is dropped."""
        recv = connection.recv

        async def gated() -> Any:
            while True:
                if state.pending:
                    if state.bucket.take():
                        self.passed += 1
                        return state.pending.popitem(last=False)[1]
                    try:  # cancelling websockets' recv loses nothing (its documentation)
                        raw = await asyncio.wait_for(recv(), state.bucket.wait_time() + 1e-3)
                    except TimeoutError:
                        continue
                else:
                    raw = await recv()
                uuid = _gui_update_uuid(raw)
                if uuid is None:
                    return raw
                if state.bucket.take():
                    state.pending.pop(uuid, None)  # a newer value supersedes the kept one
                    self.passed += 1
                    return raw
                state.pending[uuid] = raw
                state.pending.move_to_end(uuid)
                self.coalesced += 1
                if state.over_limit() and not state.dropped:
                    state.dropped = True
                    self.disconnected += 1
                    log.warning(
                        "visitor %s disconnected: more than %d GUI updates over the "
                        "limit (%g a second) within %g s",
                        client_id,
                        FLOOD_LIMIT,
                        self.rate,
                        FLOOD_WINDOW,
                    )
                    connection.transport.abort()  # unread data is discarded, not parsed

        return gated

    def _wrap(self, handlers: dict) -> None:
        """Replace the GUI update handlers in ``handlers`` by error-containing ones."""
        message_cls = _messages.GuiUpdateMessage
        originals = list(handlers.get(message_cls, []))
        if not originals or getattr(originals[0], "_fibersim_gate", False):
            return

        async def contained(cid: int, message: Any) -> None:
            await self._call(cid, message, originals)

        contained._fibersim_gate = True  # type: ignore[attr-defined]
        handlers[message_cls] = [contained]

    async def _call(self, client_id: int, message: Any, handlers: list[Any]) -> None:
        for handler in handlers:
            problem = _invalid_choice(handler, message)
            if problem is not None:  # viser's dropdown takes any value a message sends
                self._bad(client_id, message, ValueError(problem))
                continue
            try:
                if inspect.iscoroutinefunction(handler):
                    await handler(client_id, message)
                else:
                    handler(client_id, message)
            except Exception as exc:  # a value of the wrong type, an unknown property
                self._bad(client_id, message, exc)

    def _bad(self, client_id: int, message: Any, exc: Exception) -> None:
        self.bad += 1
        state = self._state(client_id)
        state.bad_since_log += 1
        now = time.monotonic()
        if now - state.bad_logged < LOG_INTERVAL:
            return
        more = state.bad_since_log - 1
        state.bad_logged, state.bad_since_log = now, 0
        updates = str(getattr(message, "updates", ""))[:80]
        log.warning(
            "visitor %s sent a GUI update that cannot be used (%s: %s; updates %s)%s",
            client_id,
            type(exc).__name__,
            str(exc)[:120] or "no detail",
            updates,
            f"; {more} more since the last line" if more else "",
        )


def _invalid_choice(handler: Any, message: Any) -> str | None:
    """Why a dropdown update is not one of its options (None: it is, or no dropdown)."""
    api = getattr(handler, "__self__", None)  # the GuiApi whose handler this is
    handle = getattr(api, "_gui_input_handle_from_uuid", {}).get(getattr(message, "uuid", None))
    updates = getattr(message, "updates", {})
    if (
        not isinstance(handle, viser.GuiDropdownHandle)
        or not isinstance(updates, dict)
        or "value" not in updates
    ):
        return None
    value, options = updates["value"], tuple(handle.options)
    if value in options:
        return None
    return f"{str(updates['value'])[:40]!r} is not one of the {len(options)} options"


__all__ = [
    "FLOOD_LIMIT",
    "FLOOD_WINDOW",
    "LOG_INTERVAL",
    "UPDATE_BURST",
    "UPDATE_RATE",
    "TokenBucket",
    "UpdateGate",
]
