"""Pause and zoom in a real browser (headless Chromium) on a simulated joint, recording: paused,
the plots stop moving while telemetry keeps reaching the page and the recording; the Window
(zoom) changes the time span drawn, also while paused, and going back restores it; resumed, the
plots catch up with the newest sample and move again.
"""
import argparse
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dashboard_harness as h  # noqa: E402

PLOTS = 4  # per joint (tools/dashboard/assets/dashboard.js kPlots)


def drawn(driver):
    """Each plot's time axis and the first and last time it drew, from one frame (one call)."""
    return h.js(driver, "[dash.view(1), dash.drawnX(1), dash.drawnPlots(1), dash.oldest(1)]")


def views(driver):
    """Each plot's time axis as drawn: [[min, max], ...]."""
    return h.js(driver, "dash.view(1)")


def one_view(driver, v=None):
    """The time axis shared by the joint's plots (fails when they differ)."""
    v = v or views(driver)
    if len(v) != PLOTS or any(x != v[0] for x in v):
        h.fail(f"the plots' time axes differ: {v}")
    return v[0]


def shows(driver, span):
    """The plots show a `span` s window."""
    lo, hi = one_view(driver)
    return abs(hi - lo - span) < 1e-6


def check_span(driver, span, what):
    """The window drawn: `span` s wide, the drawn data in it and filling it; returns [lo, hi]."""
    v, xs, counts, oldest = drawn(driver)
    lo, hi = one_view(driver, v)
    if abs((hi - lo) - span) > 1e-6:
        h.fail(f"{what}: the plots show {hi - lo:.3f} s, not the {span} s window")
    for first, last in xs:
        if first < lo - 1e-9 or last > hi + 1e-9:
            h.fail(f"{what}: drawn {first:.3f}..{last:.3f} s outside the window {lo:.3f}..{hi:.3f}")
        if first > max(lo, oldest) + 0.05 or last < hi - 0.05:
            h.fail(f"{what}: drawn {first:.3f}..{last:.3f} s, the window {lo:.3f}..{hi:.3f}")
    if min(counts) <= 100:
        h.fail(f"{what}: {counts} values drawn")
    return lo, hi


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--jointctl", required=True)
    a = ap.parse_args()
    h.need_browser()
    work = tempfile.mkdtemp(prefix="dashboard_pause_zoom.")
    server = h.Server(os.path.abspath(a.jointctl), joints=1, cwd=work)
    driver = None
    try:
        driver = h.browser()
        driver.get(server.url)
        h.wait("the page is live", lambda: h.text(driver, "conn") == "live")
        h.act(driver, "record-path", "pause.log")
        h.act(driver, "record")
        h.wait("the recording runs", lambda: h.js(driver, "dash.status.recorded") > 500)
        # More than the 5 s window on the page, so that every window below is full.
        h.wait("6 s of telemetry", lambda: h.js(driver, "dash.samples[1]") > 6000, timeout=60)
        h.wait("each plot draws", lambda: min(h.js(driver, "dash.drawnPlots(1)")) > 100)
        live = check_span(driver, 5, "live, 5 s")
        h.wait("the plots move", lambda: one_view(driver)[1] > live[1] + 0.1)

        # Paused: the plots stand still, telemetry keeps arriving and being recorded.
        # The frame drawn on pausing has the window of the frame before it (the edge it froze).
        frames = h.js(driver, "dash.frames")
        h.act(driver, "pause")
        if h.text(driver, "pause") != "Resume":
            h.fail("the Pause button does not offer Resume: " + h.text(driver, "pause"))
        h.wait("a frame after the pause", lambda: h.js(driver, "dash.frames") > frames)
        frozen = check_span(driver, 5, "paused, 5 s")
        before = drawn(driver)
        samples0 = h.js(driver, "dash.samples[1]")
        recorded0 = h.js(driver, "dash.status.recorded")
        time.sleep(1.5)  # the time is the point: nothing may move during it
        if drawn(driver) != before:
            h.fail(f"paused, the plots moved: {before} -> {drawn(driver)}")
        samples = h.js(driver, "dash.samples[1]") - samples0
        recorded = h.js(driver, "dash.status.recorded") - recorded0
        if samples < 500 or recorded < 500:  # 1.5 s at 1 kHz, however slowly the page runs
            h.fail(f"paused for 1.5 s: {samples} samples reached the page, {recorded} recorded")
        newest = h.js(driver, "dash.value(1, 't')")
        if newest < frozen[1] + 1.0:
            h.fail(f"paused, the newest sample {newest:.3f} s is not past the plots' {frozen[1]:.3f}")

        # Zoomed while paused: the window narrows and widens about the same right edge.
        for span in (1, 30, 5):  # 5: back to the start
            h.act(driver, "window", str(span))
            h.wait(f"the {span} s window drawn", lambda: shows(driver, span))
            lo, hi = check_span(driver, span, f"paused, {span} s")
            if hi != frozen[1]:
                h.fail(f"paused, zoomed to {span} s: the right edge moved {frozen[1]} -> {hi}")
        if views(driver) != [list(frozen)] * PLOTS:
            h.fail(f"the 5 s window again: {views(driver)}, not {frozen}")

        # Resumed: the plots catch up with the newest sample and scroll again.
        h.act(driver, "pause")
        if h.text(driver, "pause") != "Pause":
            h.fail("the Resume button does not go back to Pause: " + h.text(driver, "pause"))
        h.wait("the plots catch up with the newest sample",
               lambda: one_view(driver)[1] > h.js(driver, "dash.value(1, 't')") - 0.3)
        caught = check_span(driver, 5, "resumed, 5 s")
        h.wait("the plots move again", lambda: one_view(driver)[1] > caught[1] + 0.1)

        # Zoomed live, then back.
        h.act(driver, "window", "2")
        h.wait("the 2 s window drawn", lambda: shows(driver, 2))
        check_span(driver, 2, "live, 2 s")
        h.act(driver, "window", "5")
        h.wait("the 5 s window drawn", lambda: shows(driver, 5))
        check_span(driver, 5, "live, 5 s again")

        h.act(driver, "record")
        h.wait("the recording stops", lambda: h.js(driver, "dash.status.recording") is None)
    finally:
        if driver is not None:
            driver.quit()
        err = server.stop()
    if server.proc.returncode != 0:
        h.fail(f"jointctl dashboard exited {server.proc.returncode}: {err}")
    print("ok")


if __name__ == "__main__":
    main()
