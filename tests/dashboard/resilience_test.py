"""The dashboard when things go away: two browsers (two headless Chromium processes) on one
server (the joint stays driven while either is open, and when one of them quits), a lost bus
(the simulated bus cut: the page shows the joint offline, then the fault its command timeout
latched), and the server restarted under an open page (the page shows the lost connection, then
the new server's session).
"""
import argparse
import concurrent.futures
import os
import socket
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dashboard_harness as h  # noqa: E402


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--jointctl", required=True)
    a = ap.parse_args()
    h.need_browser()
    port = free_port()
    server = h.Server(a.jointctl, joints=1, port=port)
    driver = other = None
    try:
        # Two browsers (two Chromium processes, started side by side), each with the page.
        with concurrent.futures.ThreadPoolExecutor(2) as pool:
            other, driver = pool.map(lambda _: h.browser(1000, 700), range(2))
        for d in (other, driver):
            d.get(server.url)
        for d in (other, driver):
            h.wait("both pages are live", lambda: h.text(d, "conn") == "live")
        h.wait("the server counts two pages", lambda: h.js(driver, "dash.status.pages") == 2)

        # Driven from one browser, seen in the other; that browser going away leaves it driven.
        h.act(other, "btn-enable-1")
        h.act(other, "sp-1", "0.3")
        h.act(other, "sp-send-1")
        h.wait("the other browser sees the joint enabled",
               lambda: h.text(driver, "state-1") == "enabled")
        h.wait("the other browser sees the setpoint",
               lambda: abs(h.js(driver, "dash.value(1, 'sp')") - 0.3) < 1e-6)
        other.quit()
        other = None
        h.wait("the server counts one page", lambda: h.js(driver, "dash.status.pages") == 1)
        time.sleep(0.5)  # ten command timeouts
        if h.text(driver, "state-1") != "enabled":
            h.fail("closing one of two pages stopped the joint: " + h.text(driver, "faults-1"))

        # Lost bus: offline on the page, and the dashboard stops driving the joint.
        h.act(driver, "cut-bus")
        h.wait("the page shows the joint offline",
               lambda: "OFFLINE" in h.text(driver, "online-1"))
        h.wait("the dashboard stops driving it", lambda: "stopped driving" in h.text(driver, "msg-1"))
        h.act(driver, "cut-bus")  # restore: the joint's command timeout has latched a fault
        h.wait("the joint is back online", lambda: h.text(driver, "online-1") == "")
        h.wait("the page shows the latched command timeout",
               lambda: h.text(driver, "state-1") == "fault" and
               "command_timeout" in h.text(driver, "faults-1"))
        h.act(driver, "btn-clear_faults-1")
        h.wait("clear faults from the page", lambda: h.text(driver, "state-1") == "disabled")

        # The server restarted under the open page.
        first_session = h.js(driver, "dash.server")
        server.stop()
        h.wait("the page shows the lost server", lambda: h.text(driver, "conn") != "live")
        if h.js(driver, "document.getElementById('conn').dataset.state") != "lost":
            h.fail("the page does not say the server is lost: " + h.text(driver, "conn"))
        server = h.Server(a.jointctl, joints=1, port=port)
        h.wait("the page reconnects to the new server",
               lambda: h.js(driver, "document.getElementById('conn').dataset.state") ==
               "restarted", timeout=20)
        if h.js(driver, "dash.server") == first_session:
            h.fail("the page kept the old session id")
        h.wait("the new server's state is shown", lambda: h.text(driver, "state-1") == "disabled")
        if "restarted" not in h.text(driver, "conn"):
            h.fail("the banner does not say the server restarted: " + h.text(driver, "conn"))
    finally:
        for d in (other, driver):
            if d is not None:
                d.quit()
        err = server.stop()
    if server.proc.returncode != 0:
        h.fail(f"jointctl dashboard exited {server.proc.returncode}: {err}")
    print("ok")


if __name__ == "__main__":
    main()
