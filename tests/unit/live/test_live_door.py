"""The live view lets in only its own page: without the run's token, with a wrong one,
from a foreign Origin, under a foreign Host, for a file outside its folder, every
request is refused before any upgrade; oversized and malformed messages change nothing;
and through all of it the run goes on and is still steered by its own page."""

from __future__ import annotations

import asyncio
import json
import logging
from urllib.parse import urlsplit

import aiohttp
import pytest

from cosim.live.server import LiveServer, _split_host, is_loopback
from cosim.live.view import LiveView
from test_live import _live_run, ws_url


def _parts(url):
    p = urlsplit(url)
    return p.netloc, p.query.removeprefix("token=")


async def _status(session, url, **kw):
    async with session.get(url, allow_redirects=False, **kw) as r:
        return r.status, dict(r.headers), await r.read()


async def _ws_refused(session, url, **kw):
    with pytest.raises(aiohttp.WSServerHandshakeError) as info:
        async with session.ws_connect(url, **kw):
            pass
    return info.value.status


async def _attack_then_steer(url):
    """Everything a foreign page or a careless client might send, then the page's own
    pause, click and stop. Returns what each attempt got."""
    netloc, token = _parts(url)
    base, ws = f"http://{netloc}", ws_url(url)
    got = {}
    async with aiohttp.ClientSession() as s:
        got["page"] = await _status(s, url)
        got["page no token"] = (await _status(s, base + "/"))[0]
        got["page wrong token"] = (await _status(s, base + "/?token=" + "x" * 32))[0]
        got["page short token"] = (await _status(s, base + "/?token=" + token[:-1]))[0]
        got["page foreign host"] = (await _status(
            s, url, headers={"Host": f"evil.example.com:{netloc.split(':')[1]}"}))[0]
        got["page other port"] = (await _status(
            s, url, headers={"Host": "127.0.0.1:1"}))[0]
        got["script"] = (await _status(s, f"{base}/static/app.js?token={token}"))[0]
        got["script no token"] = (await _status(s, f"{base}/static/app.js"))[0]
        for name in ("../server.py", "%2e%2e/server.py", "..%2fserver.py",
                     "%2e%2e%2f__init__.py", "nothing.js"):
            got[f"static {name}"] = (await _status(
                s, f"{base}/static/{name}?token={token}"))[0]
        got["parent of static"] = (await _status(
            s, f"{base}/static/../view.py?token={token}"))[0]
        got["ws no token"] = await _ws_refused(s, f"ws://{netloc}/ws")
        got["ws wrong token"] = await _ws_refused(s, f"ws://{netloc}/ws?token={'y' * 32}")
        got["ws foreign origin"] = await _ws_refused(
            s, ws, origin="http://evil.example.com")
        got["ws null origin"] = await _ws_refused(s, ws, origin="null")
        got["ws origin of another port"] = await _ws_refused(
            s, ws, origin=f"http://127.0.0.1:{int(netloc.split(':')[1]) + 1}")
        got["ws foreign host"] = await _ws_refused(
            s, ws, headers={"Host": "rebound.example.com"}, origin="http://rebound.example.com")
        # junk on the page's own connection: ignored, the connection and the run go on
        async with s.ws_connect(ws, origin=f"http://{netloc}") as c:
            for junk in ("not json", "[1, 2]", '"stop"', "null", '{"cmd": "explode"}',
                         '{"cmd": "click", "u": "0.01", "v": 0}',
                         '{"cmd": "click", "u": NaN, "v": 0}',
                         '{"cmd": "click", "u": Infinity, "v": 0}',
                         '{"cmd": "click", "u": true, "v": 0}',
                         '{"cmd": "click", "u": 5.0, "v": 0}',
                         '{"cmd": "click", "u": 0.01}', '{"cmd": ["stop"]}'):
                await c.send_str(junk)
            await c.send_bytes(b'{"cmd": "stop"}')
            await asyncio.sleep(0.3)
            got["junk left it open"] = not c.closed
            frame = json.loads((await c.receive(timeout=5)).data)
            got["running after junk"] = frame["status"]
        # a message over 64 KiB closes that connection only
        async with s.ws_connect(ws, origin=f"http://{netloc}") as c:
            await c.send_str(json.dumps({"cmd": "pause", "pad": "x" * 70000}))
            while True:
                msg = await c.receive(timeout=5)
                if msg.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED,
                                aiohttp.WSMsgType.CLOSING):
                    break
            got["oversized closed with"] = c.close_code
        # the page's own connection still steers the run
        async with s.ws_connect(ws, origin=f"http://{netloc}") as c:
            await c.send_str(json.dumps({"cmd": "click", "u": -0.05, "v": 0.03}))
            await asyncio.sleep(0.3)
            await c.send_str(json.dumps({"cmd": "stop"}))
            await asyncio.sleep(0.3)
    return got


def test_only_the_page_of_the_printed_url_gets_in_and_steers_the_run(caplog):
    caplog.set_level(logging.WARNING, logger="cosim.live.server")
    r, got = _live_run(lambda url: asyncio.run(_attack_then_steer(url)), stop_time=30.0)
    status, headers, body = got["page"]
    assert status == 200 and b"app.js?token=" in body
    assert headers["X-Frame-Options"] == "DENY"
    csp = headers["Content-Security-Policy"]
    assert "script-src 'self'" in csp and "default-src 'none'" in csp
    assert "frame-ancestors 'none'" in csp and "unsafe-inline" not in csp
    assert got["script"] == 200
    for what in ("page no token", "page wrong token", "page short token",
                 "page foreign host", "page other port", "script no token",
                 "ws no token", "ws wrong token", "ws foreign origin", "ws null origin",
                 "ws origin of another port", "ws foreign host"):
        assert got[what] == 403, what
    for name in ("../server.py", "%2e%2e/server.py", "..%2fserver.py",
                 "%2e%2e%2f__init__.py", "nothing.js"):
        assert got[f"static {name}"] in (403, 404), name
    assert got["parent of static"] in (403, 404)
    assert got["junk left it open"] and got["running after junk"] == "running"
    assert got["oversized closed with"] == aiohttp.WSCloseCode.MESSAGE_TOO_BIG
    # the run: stopped by its own page, and moved by nothing but the page's click
    assert r.status == "stopped" and r.t_end < 25.0
    (_, a, u), (_, b, v) = r.manipulations
    assert (a, u, b, v) == ("reference.u_to", -0.05, "reference.v_to", 0.03)
    # the junk was logged once, not once a message
    ignored = [rec for rec in caplog.records if "ignored a message" in rec.getMessage()]
    assert len(ignored) == 1


def test_the_host_header_and_origin_rules():
    s = LiveServer(lambda cmd: True, "127.0.0.1", 0)
    s.port, tok = 8765, s.token
    assert len(tok) >= 16
    ok = [("127.0.0.1:8765", None), ("localhost:8765", "http://localhost:8765"),
          ("[::1]:8765", "http://[::1]:8765"), ("127.0.0.1", None)]
    for host, origin in ok:
        assert s.refusal(host, tok, origin, websocket=True) is None, host
    assert s.refusal("127.0.0.1:8765", tok, "http://evil.example.com",
                     websocket=True) == "foreign Origin 'http://evil.example.com'"
    # the page itself is not a WebSocket: a link from elsewhere still needs the token
    assert s.refusal("127.0.0.1:8765", tok, "http://evil.example.com", websocket=False) \
        is None
    assert s.refusal("127.0.0.1:8765", None, None, False) == "no token"
    assert s.refusal("127.0.0.1:8765", tok + "x", None, False) == "wrong token"
    for host in ("evil.example.com:8765", "127.0.0.1:8766", "127.0.0.1.evil.com:8765",
                 "127.0.0.1:x", "", None, "[::1]:1"):
        assert s.refusal(host, tok, None, False).startswith("foreign Host"), host
    assert _split_host("[::1]:80") == ("::1", 80) and _split_host("LocalHost") == \
        ("localhost", None)
    other = LiveServer(lambda cmd: True, "10.1.2.3", 0)
    other.port = 9
    assert other.refusal("10.1.2.3:9", other.token, "http://10.1.2.3:9", True) is None
    assert other.token != tok
    assert other.url == f"http://10.1.2.3:9/?token={other.token}"
    assert is_loopback("127.0.0.2") and is_loopback("[::1]") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("10.1.2.3")


def test_the_view_takes_only_the_commands_of_the_pages_buttons():
    v = LiveView({}, lambda f: None, meta={"half_u": 0.2, "half_v": 0.1})
    for cmd in ({"cmd": "pause"}, {"cmd": "resume", "extra": 1}, {"cmd": "stop"},
                {"cmd": "click", "u": -0.2, "v": 0.1}, {"cmd": "click", "u": 0, "v": 0}):
        assert v.command(cmd) is True, cmd
    for cmd in ({}, {"cmd": "quit"}, {"cmd": "click", "u": 0.21, "v": 0},
                {"cmd": "click", "u": 0, "v": -0.11}, {"cmd": "click", "u": float("nan"),
                                                       "v": 0},
                {"cmd": "click", "u": None, "v": 0}, {"cmd": "click", "u": False, "v": 0},
                {"cmd": "click", "u": [0], "v": 0}, {"cmd": 3}, ["pause"]):
        assert v.command(cmd) is False, cmd
    # what is queued is the command's own fields only
    assert list(v.commands)[1] == {"cmd": "resume"}
    assert len(v.commands) == 5


def test_the_cli_warns_in_one_line_for_a_host_beyond_loopback(monkeypatch, capsys, tmp_path):
    import cosim.studies.run as run_module
    from cosim.cli import main
    from cosim.core.artifacts import Outcome
    seen = {}

    def fake_run_named(name, **kw):  # the server itself is tried above
        seen.update(kw)
        return Outcome({"status": "ok", "scenario": name, "plant": "linear",
                        "paper_claim": "-"})
    monkeypatch.setattr(run_module, "run_named", fake_run_named)
    out = str(tmp_path / "x")
    assert main(["run", "lqr-step", "--live", "--host", "192.0.2.1", "--out", out]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err == ["warning: the live view listens on 192.0.2.1: anyone who can reach it "
                   "and has the printed URL can watch and steer the run"]
    assert seen["live"]["host"] == "192.0.2.1"
    assert main(["run", "lqr-step", "--live", "--out", out]) == 0
    assert capsys.readouterr().err == ""
