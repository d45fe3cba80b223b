"""The live view's server: aiohttp (asyncio) in a thread of its own.

``GET /`` is the page (``static/index.html``, plain HTML and JavaScript, no build step),
``GET /ws`` a WebSocket: the server sends every frame (JSON) to every page connected,
and passes the pages' commands (``{"cmd": "pause" | "resume" | "stop" | "click", ...}``)
to a callback. A second tab sees the same run. It listens on 127.0.0.1 unless told
otherwise; port 0 picks a free one.
"""

from __future__ import annotations

import asyncio
import json
import math
import threading
from pathlib import Path

__all__ = ["LiveServer"]

STATIC = Path(__file__).with_name("static")


class LiveServer:
    """Serve the page and the frames; ``start()`` returns once it listens.

    Parameters
    ----------
    on_command : callable
        Called (in the server's thread) with each command a page sends.
    host, port : str, int
        Where to listen (port 0: a free one; :attr:`url` tells which).
    """

    def __init__(self, on_command, host: str = "127.0.0.1", port: int = 0):
        self.on_command = on_command
        self.host, self.port = host, int(port)
        self.clients: set = set()
        self.last = None
        self._loop = None
        self._ready = threading.Event()
        self._thread = None
        self.error = None

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/"

    def start(self) -> "LiveServer":
        self._thread = threading.Thread(target=self._serve, name="live-view", daemon=True)
        self._thread.start()
        self._ready.wait(30)
        if self.error is not None:
            raise self.error
        return self

    def _serve(self) -> None:
        loop = self._loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        try:
            loop.run_until_complete(self._listen())
        except Exception as exc:  # cannot listen: told to the caller of start()
            self.error = exc
            self._ready.set()
            return
        self._ready.set()
        loop.run_forever()
        loop.run_until_complete(self._runner.cleanup())
        loop.close()

    async def _listen(self) -> None:
        from aiohttp import web
        app = web.Application()
        app.router.add_get("/", self._index)
        app.router.add_get("/ws", self._ws)
        app.router.add_static("/static/", STATIC)
        self._runner = web.AppRunner(app, access_log=None)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.host, self.port)
        await site.start()
        self.port = site._server.sockets[0].getsockname()[1]

    async def _index(self, request):
        from aiohttp import web
        return web.FileResponse(STATIC / "index.html")

    async def _ws(self, request):
        from aiohttp import WSMsgType, web
        ws = web.WebSocketResponse(heartbeat=10)
        await ws.prepare(request)
        self.clients.add(ws)
        if self.last is not None:
            await ws.send_str(self.last)
        try:
            async for msg in ws:
                if msg.type == WSMsgType.TEXT:
                    try:
                        cmd = json.loads(msg.data)
                    except ValueError:
                        continue
                    if isinstance(cmd, dict):
                        self.on_command(cmd)
        finally:
            self.clients.discard(ws)
        return ws

    # --- from the master's thread ------------------------------------------------------
    def publish(self, frame: dict) -> None:
        # JSON has no inf or NaN: a value that is not finite goes as null
        text = json.dumps({k: (v if not isinstance(v, float) or math.isfinite(v) else None)
                           for k, v in frame.items()})
        self.last = text
        if self._loop is not None and self.clients:
            self._loop.call_soon_threadsafe(self._broadcast, text)

    def _broadcast(self, text: str) -> None:
        for ws in list(self.clients):
            if not ws.closed:
                asyncio.ensure_future(ws.send_str(text))

    def close(self) -> None:
        if self._loop is not None:
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(5)
