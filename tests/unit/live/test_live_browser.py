"""The live view's page in a real browser: headless Chromium from Debian's packages
(chromium, chromium-driver; .ci/run installs them), driven by selenium. Skipped, saying
why, where they are absent (a browser cannot be downloaded at run time here)."""

from __future__ import annotations

import shutil
import threading
import time

import numpy as np
import pytest

import cosim

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
pytestmark = pytest.mark.skipif(not (CHROMIUM and DRIVER), reason="no chromium and "
                                "chromedriver on this machine (Debian packages chromium, "
                                "chromium-driver; .ci/run installs them)")


@pytest.fixture
def browser(tmp_path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--disable-quic", "--no-first-run", "--disable-background-networking",
              "--disable-component-update", "--disable-sync", "--window-size=1200,800",
              f"--user-data-dir={tmp_path / 'profile'}"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(service=Service(DRIVER), options=opts)
    yield d
    d.quit()


def _wait(cond, timeout=15.0, step=0.05):
    t = time.time()
    while time.time() - t < timeout:
        v = cond()
        if v:
            return v
        time.sleep(step)
    raise AssertionError("timed out")


def test_the_page_shows_the_run_pauses_steers_and_stops(browser):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    urls, box = [], {}

    def run():
        box["r"] = cosim.run_scenario("lqr-step", plant="linear", real_time=1.0,
                                      stop_time=30.0,
                                      live={"on_url": urls.append})
    th = threading.Thread(target=run)
    th.start()
    try:
        _wait(lambda: urls)
        # the printed URL without its token, or with another, shows no page
        bare = urls[0].split("?")[0]
        for url in (bare, bare + "?token=" + "z" * 32):
            browser.get(url)
            assert "forbidden" in browser.find_element(By.TAG_NAME, "body").text
        browser.get(urls[0])
        js = browser.execute_script
        _wait(lambda: (js("return window.frameCount") or 0) > 10)
        # no console errors on the page (its Content-Security-Policy admits all it loads)
        errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"
                  and "403" not in e["message"]]
        assert errors == []
        # the ball is drawn where the record will say, at the frame's tick
        drawn = [js("return window.drawn") for _ in range(3) if time.sleep(0.2) is None]
        # pause: the simulated clock stands, resume: it goes on
        browser.find_element(By.ID, "pause").click()
        _wait(lambda: js("return window.lastFrame.status") == "paused")
        t1 = js("return window.lastFrame.t")
        time.sleep(0.5)
        assert js("return window.lastFrame.t") == t1
        assert browser.find_element(By.ID, "clock").text == f"t = {t1:.3f} s"
        browser.find_element(By.ID, "resume").click()
        _wait(lambda: js("return window.lastFrame.t") > t1 + 0.2)
        # a click on the plate moves the set-point there
        plate = browser.find_element(By.ID, "plate")
        x, y = js("return window.toPx(-0.06, 0.04)")
        w, h = plate.size["width"], plate.size["height"]
        ActionChains(browser).move_to_element_with_offset(plate, x - w / 2, y - h / 2) \
            .click().perform()
        _wait(lambda: abs(js("return window.lastFrame.u_ref") + 0.06) < 2e-3)
        u_click = js("return window.lastFrame.u")
        _wait(lambda: js("return window.lastFrame.u") < u_click - 0.02, timeout=10)
        browser.find_element(By.ID, "stop").click()
        th.join(30)
    finally:
        if th.is_alive():  # a failed check: stop the run from the page (else it ends at 30 s)
            try:
                browser.execute_script("window.sendCommand({cmd: 'stop'})")
            except Exception:
                pass
            th.join(40)
    r = box["r"]
    assert r.status == "stopped"
    for d in drawn:
        assert d["u"] == r["u"][d["tick"]] and d["v"] == r["v"][d["tick"]]
        px = js("return window.toPx(arguments[0], arguments[1])", d["u"], d["v"])
        assert px == pytest.approx([d["x"], d["y"]])
    (k, name, u), (_, _, v) = r.manipulations
    assert name == "reference.u_to" and u == pytest.approx(-0.06, abs=2e-3)
    assert r["u_ref"][-1] == u and r["v_ref"][-1] == v
    again = cosim.run_scenario("lqr-step", plant="linear", stop_time=r.t_end,
                               manipulations=r.manipulations)
    assert np.array_equal(again["u"], r["u"]) and np.array_equal(again["v"], r["v"])
