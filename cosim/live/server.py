"""The live view's server: aiohttp (asyncio) in a thread of its own, open only to its page.

``GET /?token=T`` is the page (``static/index.html``, plain HTML and JavaScript, no build
step), ``GET /static/NAME?token=T`` its files, ``GET /ws?token=T`` a WebSocket: the server
sends every frame (JSON) to every page connected and passes the pages' commands
(``{"cmd": "pause" | "resume" | "stop" | "click", ...}``) to a callback, which says
whether it took them. A second tab with the same URL sees the same run.

Browsers do not apply the same-origin rule to WebSockets, and any page open in the same
browser can reach a server on 127.0.0.1, so the server applies the rules itself, before
anything else (as Jupyter Server does):

- **a token per run** (:func:`secrets.token_urlsafe`, 32 characters) in the URL it
  prints, required on every request (the page hands it on to its script and its
  WebSocket), compared in constant time;
- **the Host header** must name an address the server listens on (``127.0.0.1``,
  ``localhost``, ``[::1]``, the host it was given; for a wildcard host also this
  machine's name and addresses) and its port: a DNS-rebinding page reaches the server
  under a foreign name and is refused;
- **the WebSocket's Origin** must be the page's own (``http://`` + the Host). A client
  that sends no Origin is not a browser page (a script of the user's, which has the
  token); one with any other Origin is refused;
- everything refused gets 403 (404 for a file not in ``static/``) before any upgrade;
  the page is served with a Content-Security-Policy that admits its own script and
  style only, and ``X-Frame-Options: DENY``;
- **messages:** one over :data:`MAX_MESSAGE` bytes closes that connection (1009);
  junk (not JSON, not an object, a command the callback refuses) is ignored, and the
  first of it logged (:attr:`LiveServer.junk` counts all).

It listens on 127.0.0.1 unless told otherwise; port 0 picks a free one.
"""

from __future__ import annotations

import asyncio
import hmac
import ipaddress
import json
import logging
import secrets
import socket
import threading
from pathlib import Path
from urllib.parse import quote

from cosim.core.artifacts import dumps

__all__ = ["LiveServer", "MAX_MESSAGE", "LOOPBACK"]

STATIC = Path(__file__).with_name("static")
#: the largest message a page may send, in bytes (a command is a few dozen)
MAX_MESSAGE = 64 * 1024
#: names of this machine every server answers to
LOOPBACK = ("127.0.0.1", "localhost", "::1")
log = logging.getLogger(__name__)


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a name or an address) stays on this machine."""
    if host.strip("[]").lower() in LOOPBACK:
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def _split_host(header: str) -> tuple[str, int | None]:
    """``"127.0.0.1:8765"`` -> ("127.0.0.1", 8765); ``"[::1]:80"`` -> ("::1", 80)."""
    header = header.strip().lower()
    if header.startswith("["):
        name, _, rest = header[1:].partition("]")
        port = rest[1:] if rest.startswith(":") else ""
    elif header.count(":") == 1:
        name, _, port = header.partition(":")
    else:
        name, port = header, ""
    try:
        return name, (int(port) if port else None)
    except ValueError:
        return name, -1


class LiveServer:
    """Serve the page and the frames; ``start()`` returns once it listens.

    Parameters
    ----------
    on_command : callable
        ``on_command(cmd: dict) -> bool``, called (in the server's thread) with each
        command a page sends; False: the command was refused (counted as junk).
    host, port : str, int
        Where to listen (port 0: a free one; :attr:`url` tells which).
    """

    def __init__(self, on_command, host: str = "127.0.0.1", port: int = 0):
        self.on_command = on_command
        self.host, self.port = host, int(port)
        self.token = secrets.token_urlsafe(24)
        self.clients: set = set()
        self.last = None
        self.junk = 0
        self.refused = 0
        self._loop = None
        self._ready = threading.Event()
        self._thread = None
        self.error = None
        self._names = self._own_names(host)
        self._files = {p.name for p in STATIC.iterdir() if p.is_file()}

    @staticmethod
    def _own_names(host: str) -> set:
        names = set(LOOPBACK) | {host.strip("[]").lower()}
        if host in ("0.0.0.0", "::", ""):  # every interface: this machine's names too
            for name in {socket.gethostname(), socket.getfqdn()}:
                names.add(name.lower())
                try:
                    names |= {a[4][0] for a in socket.getaddrinfo(name, None)}
                except OSError:
                    pass
        return names

    @property
    def url(self) -> str:
        """The page's address, token included: the one to open."""
        host = self.host
        if host in ("0.0.0.0", "::", ""):
            host = socket.gethostname()
        elif ":" in host:
            host = f"[{host}]"
        return f"http://{host}:{self.port}/?token={quote(self.token)}"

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
        app = web.Application(middlewares=[self._guard()])
        app.router.add_get("/", self._index)
        app.router.add_get("/ws", self._ws)
        app.router.add_get("/static/{name}", self._static)
        self._runner = web.AppRunner(app, access_log=None)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.host, self.port)
        await site.start()
        self.port = site._server.sockets[0].getsockname()[1]

    # --- the door ---------------------------------------------------------------------
    def refusal(self, host: str | None, token: str | None, origin: str | None,
                websocket: bool) -> str | None:
        """Why a request with these headers is refused (None: it is let in)."""
        name, port = _split_host(host or "")
        if name not in self._names or port not in (None, self.port):
            return f"foreign Host {host!r}"
        if not token or not hmac.compare_digest(token.encode(), self.token.encode()):
            return "no token" if not token else "wrong token"
        if websocket and origin is not None and origin.lower() != f"http://{host.lower()}":
            return f"foreign Origin {origin!r}"
        return None

    def _guard(self):
        from aiohttp import web

        @web.middleware
        async def guard(request, handler):
            why = self.refusal(request.headers.get("Host"), request.query.get("token"),
                               request.headers.get("Origin"), request.path == "/ws")
            if why is not None:
                self.refused += 1
                log.warning("live view: refused %s %s: %s", request.method, request.path,
                            why)
                return web.Response(status=403, text=f"forbidden: {why}\n")
            response = await handler(request)
            if not response.prepared:
                response.headers["X-Frame-Options"] = "DENY"
                response.headers["X-Content-Type-Options"] = "nosniff"
                response.headers["Referrer-Policy"] = "no-referrer"
                response.headers["Cache-Control"] = "no-store"
            return response
        return guard

    async def _index(self, request):
        from aiohttp import web
        html = (STATIC / "index.html").read_text().replace("{{token}}", quote(self.token))
        host = request.headers["Host"]
        csp = ("default-src 'none'; script-src 'self'; style-src 'self'; img-src data:; "
               f"connect-src ws://{host}; base-uri 'none'; form-action 'none'; "
               "frame-ancestors 'none'")
        return web.Response(text=html, content_type="text/html",
                            headers={"Content-Security-Policy": csp})

    async def _static(self, request):
        from aiohttp import web
        name = request.match_info["name"]
        if name not in self._files:  # only the folder's own files, by name
            raise web.HTTPNotFound()
        return web.FileResponse(STATIC / name)

    async def _ws(self, request):
        from aiohttp import WSMsgType, web
        ws = web.WebSocketResponse(heartbeat=10, max_msg_size=MAX_MESSAGE)
        await ws.prepare(request)
        self.clients.add(ws)
        if self.last is not None:
            await ws.send_str(self.last)
        try:
            async for msg in ws:
                if msg.type == WSMsgType.TEXT:
                    self._take(msg.data)
                elif msg.type == WSMsgType.BINARY:
                    self._reject("a binary message")
        finally:
            self.clients.discard(ws)
        return ws

    def _take(self, text: str) -> None:
        try:
            cmd = json.loads(text)
        except ValueError:
            return self._reject("not JSON")
        if not isinstance(cmd, dict):
            return self._reject("not a JSON object")
        try:
            taken = self.on_command(cmd)
        except Exception:  # nothing a page sends may take the server down
            log.exception("live view: command %r raised", cmd)
            taken = False
        if taken is False:
            self._reject(f"command {str(cmd)[:80]} refused")

    def _reject(self, why: str) -> None:
        self.junk += 1
        if self.junk == 1:
            log.warning("live view: ignored a message from a page (%s); further ones are "
                        "ignored without a word", why)

    # --- from the master's thread ------------------------------------------------------
    def publish(self, frame: dict) -> None:
        # JSON has no inf or NaN: a value that is not finite goes as null
        text = dumps(frame, indent=None)
        self.last = text
        if self._loop is not None and self.clients:
            self._loop.call_soon_threadsafe(self._broadcast, text)

    def _broadcast(self, text: str) -> None:
        for ws in list(self.clients):
            if not ws.closed:
                asyncio.ensure_future(ws.send_str(text))

    def close(self) -> None:
        """Say goodbye to every page (close 1001, after the last frame), then stop."""
        if self._loop is not None:
            bye = asyncio.run_coroutine_threadsafe(self._goodbye(), self._loop)
            try:
                bye.result(5)
            except Exception:  # a page that does not answer its close: stop all the same
                pass
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(5)

    async def _goodbye(self) -> None:
        from aiohttp import WSCloseCode
        await asyncio.gather(*(ws.close(code=WSCloseCode.GOING_AWAY, message=b"run ended")
                               for ws in list(self.clients)), return_exceptions=True)
