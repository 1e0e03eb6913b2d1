"""The dashboard in a real browser (headless Chromium) on a simulated joint: the page loads and
its plots receive live telemetry; enable + a torque setpoint moves the joint; an out-of-range
parameter write and a write the joint refuses show their errors; closing the page disables the
joint. Saves a screenshot (--screenshot).
"""
import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dashboard_harness as h  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--jointctl", required=True)
    ap.add_argument("--screenshot", required=True, help="PNG to write")
    a = ap.parse_args()
    h.need_browser()
    server = h.Server(a.jointctl, joints=1)
    driver = None
    try:
        driver = h.browser()
        driver.get(server.url)
        h.wait("the page is live", lambda: h.text(driver, "conn") == "live")
        # Live data: samples arrive at the telemetry rate and the plots draw them.
        s0 = h.wait("telemetry reaches the page", lambda: h.js(driver, "dash.samples[1]"))
        time.sleep(1.0)
        s1 = h.js(driver, "dash.samples[1]")
        if s1 - s0 < 300:  # 1 kHz telemetry: ~1000 in a second, however slowly the page draws
            h.fail(f"{s1 - s0} samples in 1 s: not the telemetry's full rate")
        h.wait("each plot draws the telemetry",
               lambda: min(h.js(driver, "dash.drawnPlots(1)")) > 100)
        if h.text(driver, "state-1") != "disabled":
            h.fail("the simulated joint starts " + h.text(driver, "state-1"))

        # Parameter table: read, then a value outside the spec's range, shown as refused.
        h.wait("the parameter table is read", lambda: h.text(driver, "pv-pi_kp") != "")
        kp_before = h.text(driver, "pv-pi_kp")
        h.act(driver, "pin-pi_kp", "1000")
        h.act(driver, "pset-pi_kp")
        answer = h.wait("the out-of-range write is answered", lambda: h.text(driver, "pr-pi_kp")
                        if h.text(driver, "pr-pi_kp") not in ("", "ok") else None)
        if "outside 0..100" not in answer:
            h.fail("out-of-range pi_kp answered: " + answer)
        if h.text(driver, "pv-pi_kp") != kp_before:
            h.fail("the refused write changed the shown value")

        # Backup as TOML, restored with one value changed: the table shows the new value.
        fetch = ("const done = arguments[arguments.length - 1];"
                 "fetch(arguments[0], arguments[1]).then((r) => r.text()).then(done);")
        backup = driver.execute_async_script(fetch, "api/backup?node=1", {})
        if "\npi_ki = " not in backup:
            h.fail("the backup has no pi_ki: " + backup[:200])
        lines = [ln for ln in backup.splitlines() if " = " in ln]
        changed = "\n".join("pi_ki = 2.5" if ln.startswith("pi_ki = ") else ln for ln in lines)
        answer = driver.execute_async_script(fetch, "api/restore?node=1",
                                             {"method": "POST", "body": "[parameters]\n" + changed})
        if f'"ok":true,"applied":{len(lines)}' not in answer:
            h.fail("restore answered " + answer)
        h.act(driver, "param-read")
        h.wait("the restored value is shown", lambda: h.text(driver, "pv-pi_ki") == "2.5 1/s")

        # Enable and Set given at once reach the server in that order (two requests in flight
        # could arrive the other way round: the setpoint refused as not enabled). Six times.
        refused = driver.execute_async_script("""
            const done = arguments[arguments.length - 1];
            (async () => {
              const refused = [];
              for (let i = 0; i < 6; ++i) {
                const answers = [post('/api/state', {node: 1, op: 'enable'}, 1),
                  post('/api/setpoint', {node: 1, value: '0.2'}, 1),
                  post('/api/state', {node: 1, op: 'disable'}, 1)];
                for (const a of await Promise.all(answers)) if (!a.ok) refused.push(a.error);
              }
              return refused;
            })().then(done);""")
        if refused:
            h.fail(f"commands given at once were refused: {refused}")

        # Enable and a torque setpoint (clicked without waiting): the joint moves.
        q0 = h.js(driver, "dash.value(1, 'q')")
        h.js(driver, "delete dash.last['/api/setpoint']")
        h.act(driver, "btn-enable-1")
        h.act(driver, "sp-1", "0.5")
        h.act(driver, "sp-send-1")
        h.wait("the joint is enabled", lambda: h.text(driver, "state-1") == "enabled")
        h.wait("the setpoint is taken", lambda: h.js(driver, "dash.last['/api/setpoint']"))
        if not h.js(driver, "dash.last['/api/setpoint'].ok"):
            h.fail("the setpoint after Enable: " + str(h.js(driver, "dash.last['/api/setpoint']")))
        h.wait("the measured torque follows the setpoint",
               lambda: abs(h.js(driver, "dash.value(1, 'tq')") - 0.5) < 0.15, timeout=5)
        h.wait("the link moves", lambda: abs(h.js(driver, "dash.value(1, 'q')") - q0) > 0.01,
               timeout=5)
        # Still enabled after several command timeouts (50 ms): the dashboard keeps it covered.
        time.sleep(0.5)
        if h.text(driver, "state-1") != "enabled":
            h.fail("the joint left enabled while the page was open: " + h.text(driver, "faults-1"))
        # A setpoint beyond the joint's max_joint_torque_nm is not sent.
        h.act(driver, "sp-1", "500")
        h.act(driver, "sp-send-1")
        h.wait("the setpoint beyond the limit is refused",
               lambda: "max_joint_torque_nm" in h.text(driver, "msg-1"))
        # The joint refuses parameter writes while enabled: its answer is shown.
        h.act(driver, "pin-pi_kp", "0.02")
        h.act(driver, "pset-pi_kp")
        # Waits for the refusal itself: the cell still shows the restore's "ok" until the answer
        # arrives, and reading that raced the answer (an accepted write times out here).
        h.wait("the write while enabled is refused",
               lambda: "refused" in h.text(driver, "pr-pi_kp"))
        # A 1 Nm step test from the setpoint: its metrics come from the measured response.
        h.act(driver, "step-amp-1", "1")
        h.act(driver, "step-run-1")
        step = h.wait("the step test's result", lambda: h.js(driver, "dash.step"), timeout=10)
        if not step["ok"] or not (0 < step["rise_s"] < 0.2) or abs(step["final_error_nm"]) > 0.2:
            h.fail(f"step result: {step}")
        if "rise (10-90 %)" not in h.text(driver, "step-metrics-1"):
            h.fail("the step metrics are not shown: " + h.text(driver, "step-metrics-1"))
        # A sweep (the page's button, 10 frequencies 1..50 Hz): the Bode plot of the torque loop.
        h.act(driver, "step-amp-1", "0.5")
        h.act(driver, "sweep-run-1")
        sweep = h.wait("the sweep's result", lambda: h.js(driver, "dash.sweep"), timeout=30)
        if not sweep["ok"] or len(sweep["hz"]) != 10:
            h.fail(f"sweep result: {sweep}")
        # Tracks at 1 Hz; lags at 50 Hz.
        if abs(sweep["gain_db"][0]) > 3 or abs(sweep["phase_deg"][0]) > 20 or \
                sweep["phase_deg"][-1] > -45:
            h.fail(f"sweep: gain {sweep['gain_db']} dB, phase {sweep['phase_deg']} deg")
        if h.js(driver, "document.getElementById('sweep-1').hidden"):
            h.fail("the Bode plot is not shown")
        drawn = h.js(driver, "dash.results(1)")
        if drawn["step"] != len(step["t"]) or drawn["bode"] != [len(sweep["hz"])] * 2:
            h.fail(f"the step response and Bode plots draw {drawn}, not the results' "
                   f"{len(step['t'])} and {len(sweep['hz'])} points")
        frames = h.js(driver, "dash.frames")
        h.wait("a frame with the Bode plot", lambda: h.js(driver, "dash.frames") > frames + 2)
        driver.save_screenshot(a.screenshot)
        print("screenshot:", a.screenshot)

        # Closing the (only) page disables the joint: not a command-timeout fault.
        driver.quit()
        driver = None
        h.wait("jointctl disables the joint",
               lambda: "node 1 disabled: the last dashboard page closed" in server.err())
        status = h.first_status(server.url)
        j = status["joints"][0]
        if j["state"] != "disabled" or "last dashboard page closed" not in j["message"]:
            h.fail(f"after the page closed the joint is {j['state']} ({j['faults']}): "
                   f"{j['message']!r}")
    finally:
        if driver is not None:
            driver.quit()
        err = server.stop()
    if "node 1 disabled: the last dashboard page closed" not in err:
        h.fail("jointctl did not report disabling the joint: " + err)
    if server.proc.returncode != 0:
        h.fail(f"jointctl dashboard exited {server.proc.returncode}: {err}")
    print("ok")


if __name__ == "__main__":
    main()
