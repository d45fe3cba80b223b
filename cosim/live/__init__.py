"""The live view: a running simulation in the browser.

:func:`attach` starts the server (:mod:`cosim.live.server`, aiohttp) and adds the view
(:mod:`cosim.live.view`) to a master as observer and manipulator; the page is plain
HTML/JavaScript in ``static/`` (no build step). ``python -m cosim run NAME --live``
uses it.
"""

from __future__ import annotations

import warnings

from cosim.live.view import FRAME_SIGNALS, LiveView

__all__ = ["attach", "LiveSession", "LiveView", "LiveViewWarning", "FRAME_SIGNALS"]


class LiveViewWarning(UserWarning):
    """A live view served beyond this machine (a ``host`` other than loopback)."""


class LiveSession:
    """A view attached to a master and its server; ``close()`` stops the server."""

    def __init__(self, view, server):
        self.view, self.server = view, server

    @property
    def url(self) -> str:
        """The page's address with the run's token: the one to open."""
        return self.server.url

    def close(self) -> None:
        self.server.close()


def attach(master, sources: dict, reference=None, host: str = "127.0.0.1", port: int = 0,
           meta: dict | None = None, fps: float = 25.0) -> LiveSession:
    """Serve a live view of ``master``'s next run.

    Parameters
    ----------
    master : Master
    sources : dict
        ``{name: "component.port"}``; the names of :data:`FRAME_SIGNALS` found here are
        sent in every frame.
    reference : component, optional
        The reference a click moves (``set_point(u, v)``).
    host, port : str, int
        Where to listen (127.0.0.1; port 0: a free one). Another host than loopback
        warns once (:class:`LiveViewWarning`): the token is then all that keeps the
        run to those who were given its URL.
    meta : dict, optional
        Sent with every frame (``half_u``, ``half_v``, ``title``).
    fps : float
        Frames per second of wall time.

    Returns
    -------
    LiveSession
        ``.url`` the page's address, with the run's token (:mod:`cosim.live.server`
        says who is let in).
    """
    from cosim.live.server import LiveServer, is_loopback
    picked = {k: v for k, v in sources.items() if k in FRAME_SIGNALS}
    if not hasattr(reference, "set_point"):  # a reference a click cannot move (Ker's)
        reference = None
    if not is_loopback(host):
        warnings.warn(f"live view on {host}: anyone who can reach it and has the URL can "
                      "watch and steer the run", LiveViewWarning, stacklevel=2)
    server = LiveServer(lambda cmd: view.command(cmd), host, port)
    view = LiveView(picked, server.publish, reference, fps=fps, meta=meta)
    server.start()
    master.observe(view)
    master.manipulate(view)
    return LiveSession(view, server)
