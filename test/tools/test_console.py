#!/usr/bin/env python3
"""The operator console (docs/console.md) in a real browser: headless Chromium (Debian's chromium and
chromium-driver, driven by python3-selenium) against a real-time HIL run on the UDP bus, in a
private network namespace (test/netns_run.sh: multicast cannot leave it).

- the page loads from the console alone (its own copy of dygraphs), with write access from the
  token in the URL the console printed;
- a run started from the page (scenario steady.toml, SMC, with the fault gateway) fills the traces,
  which keep updating;
- the target set from 0.20 to 0.25 on the page is acknowledged, and the plant's slip follows it;
- one SMC gain set on the page is acknowledged and listed as an operator action; an out-of-range
  value is refused with its range;
- a bus fault from the catalogue is taken by the run's gateway, an I/O fault (valve_stuck) by its
  plantd, each with its bench interval; CSV and PNG exports download;
- a wrong token, an unknown op and a message that is not JSON get clear errors (the console lives
  on); a WebSocket from another origin is refused;
- stopped from the page, the run's telemetry log holds the operator actions and `hil report` lists
  them; a read-only console replays that run folder, with the recorded actions and no write control.
A screenshot of the live page is kept as a test artefact (ARTEFACT_DIR/console.png).

usage: test_console.py HIL_BINARY WORK_DIR ARTEFACT_DIR      (exit 77: a tool is missing)
"""
import glob
import os
import shutil
import signal
import socket
import subprocess
import sys
import time

from checklist import check, report

ECU_BUS = "udp://239.74.163.3:43113"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_console(hil, args, log):
    proc = subprocess.Popen([hil, "console"] + args, stdout=subprocess.PIPE, stderr=open(log, "w"), text=True)
    line = proc.stdout.readline()
    if not line.startswith("console: "):
        proc.wait(timeout=10)
        return proc, ""
    return proc, line.split(" ", 1)[1].strip()


def stop_console(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        return -9


def until(driver, condition, timeout=20, poll=0.1):
    """True once condition(driver) holds, False if it did not within `timeout` seconds."""
    from selenium.common.exceptions import TimeoutException
    from selenium.webdriver.support.ui import WebDriverWait
    try:
        WebDriverWait(driver, timeout, poll).until(condition)
        return True
    except TimeoutException:
        return False


def ws_handshake(port, origin):
    """The HTTP status line of a WebSocket upgrade from `origin` ("" if the server closed it)."""
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall((f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                   f"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
                   f"Origin: {origin}\r\n\r\n").encode())
        try:
            data = s.recv(4096)
        except (ConnectionResetError, socket.timeout):
            data = b""
    return data.split(b"\r\n", 1)[0].decode(errors="replace")


def main():
    hil, work, artefacts = sys.argv[1], os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3])
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
        from selenium.webdriver.common.by import By
        from selenium.webdriver.support.ui import Select
    except ImportError:
        print("SKIPPED: needs python3-selenium (scripts/setup.sh installs it)")
        return 77
    for tool in ("/usr/bin/chromium", "/usr/bin/chromedriver"):
        if not os.path.exists(tool):
            print(f"SKIPPED: needs {tool} (apt-get install chromium chromium-driver)")
            return 77
    shutil.rmtree(work, ignore_errors=True)
    downloads = os.path.join(work, "downloads")
    os.makedirs(downloads)
    os.makedirs(artefacts, exist_ok=True)
    runs = os.path.join(work, "runs with space")

    port = free_port()
    console, url = start_console(hil, ["--write", "--port", str(port), "--can", "udp", "--ecu-can", ECU_BUS,
                                       "--out", runs], os.path.join(work, "console.log"))
    check("hil console --write prints its URL with a session token", "?token=" in url, url)
    if not url:
        print(open(os.path.join(work, "console.log")).read()[-2000:])
        return report()
    token = url.split("token=")[1]

    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1400,1000",
              f"--user-data-dir={os.path.join(work, 'chromium profile')}"):
        opts.add_argument(a)
    opts.add_experimental_option("prefs", {"download.default_directory": downloads,
                                           "download.prompt_for_download": False})
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    run_folder = ""
    try:
        driver.set_script_timeout(30)
        driver.get(url)
        text = lambda css: driver.find_element(By.CSS_SELECTOR, css).text  # noqa: E731
        js = driver.execute_script
        connected = until(driver, lambda d: text("#access") == "write" and text("#mode") == "live")
        check("the page connects: live, write access", connected, text("#access") + " / " + text("#mode"))
        errors = [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]
        check("the page loads without a script error (its own dygraphs, no CDN)", not errors, f"{errors[:3]}")

        # Start a run from the page.
        Select(driver.find_element(By.ID, "scenario")).select_by_visible_text("steady.toml")
        Select(driver.find_element(By.ID, "run-controller")).select_by_visible_text("smc")
        d = driver.find_element(By.ID, "duration")
        d.clear()
        d.send_keys("45")
        driver.find_element(By.ID, "start").click()
        started = until(driver, lambda d: js("return hil.samples()") > 50, 30, 0.2)
        check("a run started from the page fills the traces", started,
              text("#run-status") + " | " + open(os.path.join(work, "console.log")).read()[-800:])
        n1 = js("return hil.samples()")
        time.sleep(1.5)
        n2 = js("return hil.samples()")
        check("the traces keep updating (about 100 samples a second)", n2 - n1 >= 50, f"{n1} -> {n2}")
        folders = [f for f in glob.glob(os.path.join(runs, "*")) if os.path.isdir(f)]
        run_folder = folders[0] if folders else ""

        # Settled at 0.20, then the target to 0.25 from the page.
        check("the run reaches t = 8 s",
              until(driver, lambda d: js("return hil.last('t', 0.01)[0] || 0") > 8.0, 30, 0.2))
        before = js("return hil.last('slip', 2)")
        mean_before = sum(before) / max(1, len(before))
        check("before: the slip holds the target 0.20", abs(mean_before - 0.20) < 0.03, f"{mean_before:.4f}")
        tgt = driver.find_element(By.ID, "target")
        tgt.clear()
        tgt.send_keys("0.25")
        driver.find_element(By.ID, "target-set").click()
        acked = until(driver, lambda d: "accepted" in text("#target-status"))
        check("the target 0.25 is acknowledged by the ECU", acked, text("#target-status"))
        t_set = js("return hil.last('t', 0.01)[0]")
        followed = False
        for _ in range(100):
            time.sleep(0.1)
            if js("return hil.last('t', 0.01)[0]") - t_set < 3.0:
                continue
            s = js("return hil.last('slip', 1)")
            tg = js("return hil.last('target', 1)")
            mean = sum(s) / max(1, len(s))
            if abs(mean - 0.25) < 0.02 and tg and all(abs(x - 0.25) < 1e-6 for x in tg):
                followed = True
                break
        check("the slip follows to 0.25 within 3 to 10 s (mean of the last second within 0.02)", followed,
              f"mean {mean:.4f}, target trace {tg[-1] if tg else None}")

        # One gain, in range and out of it.
        row = "tr[data-name='smc.boundary_layer_psi']"
        inp = driver.find_element(By.CSS_SELECTOR, row + " input.value")
        inp.clear()
        inp.send_keys("0.3")
        driver.find_element(By.CSS_SELECTOR, row + " button.set").click()
        ok = until(driver, lambda d: text(row + " .status").startswith("accepted"))
        check("a gain (smc.boundary_layer_psi = 0.3) is acknowledged", ok, text(row + " .status"))
        logged = until(driver, lambda d: "set smc.boundary_layer_psi=0.3: accepted" in text("#actions"))
        check("and listed as an operator action", logged, text("#actions")[-300:])
        inp.clear()
        inp.send_keys("1000")
        driver.find_element(By.CSS_SELECTOR, row + " button.set").click()
        until(driver, lambda d: text(row + " .status").startswith("refused"))
        st = text(row + " .status")
        check("an out-of-range gain is refused with its range", "refused" in st and "out of range [" in st, st)

        # A change from a script while the page watches: hil set, the same ParamSet path.
        hs = subprocess.run([hil, "set", "--can", ECU_BUS, "pid.kp=21.5"], capture_output=True, text=True, timeout=30)
        check("hil set during the run: accepted (exit 0)", hs.returncode == 0 and "accepted" in hs.stdout,
              hs.stdout + hs.stderr)
        seen = until(driver, lambda d: "hil set: set pid.kp=21.5: accepted" in text("#actions"))
        check("and the page lists it among the operator actions", seen, text("#actions")[-300:])

        # A live fault from the catalogue.
        t_fault = js("return hil.last('t', 0.01)[0]")
        js("""window.drawnFlags = []; const el = document.getElementById('fault-flags');
              new MutationObserver(() => window.drawnFlags.push(el.textContent))
                .observe(el, {childList: true, subtree: true, characterData: true});""")
        Select(driver.find_element(By.ID, "fault")).select_by_value("corrupt_crc_hitch")
        driver.find_element(By.ID, "inject").click()
        taken = until(driver, lambda d: "ok: live" in text("#fault-status"))
        check("a catalogue fault is taken by the run's gateway", taken, text("#fault-status"))
        names = {"SensorTimeout", "CrcError", "CounterError", "Watchdog", "SensorInvalid", "TaskOverrun",
                 "OutputSaturated", "SignalOutOfRange"}
        # (The Safe state lasts about 0.6 s and the page gets a status every 0.2 s: the statuses it
        # received and what it drew in #fault-flags meanwhile are read back.)
        drawn = set()
        safe = []
        for _ in range(100):
            drawn = set(" ".join(t for t in js("return window.drawnFlags") if t != "none").split())
            safe = js("return hil.messages.filter(m => m.type === 'status' && m.ecu && m.ecu.state === 'Safe'"
                      " && m.ecu.fault_flags.length > 0 && m.t >= arguments[0]).map(m => m.ecu.fault_flags)",
                      t_fault)
            if safe and drawn:
                break
            time.sleep(0.05)
        check("the ECU's reaction shows: Safe, with its fault flags by name",
              bool(safe) and set(sum(safe, [])) <= names and bool(drawn) and drawn <= names,
              f"statuses in Safe {safe[:3]}, drawn {drawn}")
        back = until(driver, lambda d: text("#ecu-state") == "Run", 5, 0.05)
        check("and Run again once the fault has ended", back, text("#ecu-state"))
        Select(driver.find_element(By.ID, "fault")).select_by_value("valve_stuck")
        driver.find_element(By.ID, "inject").click()
        back = until(driver, lambda d: "ok: live io" in text("#fault-status") and "(bench time)" in text("#fault-status"))
        check("an I/O fault of the catalogue (valve_stuck) is taken by plantd, with its bench interval", back,
              text("#fault-status"))

        # Exports.
        driver.find_element(By.ID, "export-csv").click()
        driver.find_element(By.ID, "export-png").click()
        got = []
        for _ in range(100):
            got = [f for f in os.listdir(downloads) if not f.endswith(".crdownload")]
            if any(f.endswith(".csv") for f in got) and any(f.endswith(".png") for f in got):
                break
            time.sleep(0.1)
        csvs = [f for f in got if f.endswith(".csv")]
        head = open(os.path.join(downloads, csvs[0])).readline().strip() if csvs else ""
        check("CSV export of the visible window: every trace as a column",
              head == "t_s,slip,target,depth_m,stroke_m,pressure_Pa,draft_N,valve_V", f"{got} {head}")
        pngs = [f for f in got if f.endswith(".png")]
        check("PNG export", bool(pngs) and open(os.path.join(downloads, pngs[0]), "rb").read(8) == b"\x89PNG\r\n\x1a\n",
              f"{got}")

        # Bad requests: clear errors, the console lives on.
        r = js("return hil.send({op: 'set', name: 'smc.boundary_layer_psi', value: 0.2, token: 'x'})")
        check("a write with a wrong token is refused, saying why", not r.get("ok") and "token" in r.get("text", ""),
              f"{r}")
        r = js("return hil.send({op: 'launch'})")
        check("an unknown op: an error naming the ops", "unknown op" in r.get("text", ""), f"{r}")
        r = driver.execute_async_script("""
            const done = arguments[arguments.length - 1];
            const ws = new WebSocket('ws://' + location.host + '/ws');
            ws.onmessage = (e) => { const m = JSON.parse(e.data);
              if (m.type === 'hello') ws.send('{not json');
              else if (m.type === 'error') { done(m.text); ws.close(); } };
            setTimeout(() => done('no answer'), 5000);""")
        check("a message that is not JSON: a clear error", "not JSON" in r, r)
        check("a WebSocket from another origin is refused", "101" not in ws_handshake(port, "http://evil.example"),
              ws_handshake(port, "http://evil.example"))
        check("one from the page's own origin is accepted", "101" in ws_handshake(port, f"http://127.0.0.1:{port}"))
        check("the console still runs", console.poll() is None)

        driver.save_screenshot(os.path.join(artefacts, "console.png"))
        check("a screenshot of the live page is kept", os.path.getsize(os.path.join(artefacts, "console.png")) > 10000)

        # Stop from the page.
        driver.find_element(By.ID, "stop").click()
        ended = until(driver, lambda d: "ended" in text("#actions"), 30, 0.2)
        check("stopped from the page, the run ends (an action says how)", ended, text("#actions")[-300:])
    finally:
        driver.quit()
        rc = stop_console(console)
    check("hil console ends with 0 on SIGINT", rc == 0, f"rc {rc}")

    rep = subprocess.run([hil, "report", run_folder, "--no-plots"], capture_output=True, text=True, timeout=120) \
        if run_folder else None
    out = rep.stdout if rep else ""
    check("hil report lists the operator actions recorded with the run",
          "Operator actions:" in out and "set target_slip=0.25: accepted" in out
          and "set smc.boundary_layer_psi=1000: refused: out of range" in out and "fault corrupt_crc_hitch" in out
          and "hil set: set pid.kp=21.5: accepted" in out,
          out[-900:] + (rep.stderr[-300:] if rep else "no run folder"))
    check("... and the live faults that took effect, at their bench time: the gateway's and plantd's",
          "Live faults: 2" in out and "live 1: corrupt_crc HitchSensors for" in out
          and "live io 1: valve_stuck valve for" in out, out[out.find("Live faults"):][:600])

    # Replay of that run folder, read-only.
    port2 = free_port()
    replay, url2 = start_console(hil, ["--replay", run_folder, "--speed", "8", "--port", str(port2)],
                                 os.path.join(work, "replay.log"))
    check("hil console --replay: a read-only URL (no token)", url2 and "token" not in url2, url2)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    try:
        driver.get(url2)
        text = lambda css: driver.find_element(By.CSS_SELECTOR, css).text  # noqa: E731
        check("the replay fills the traces",
              until(driver, lambda d: text("#mode") == "replay" and d.execute_script("return hil.samples()") > 200))
        check("read-only: the write controls are disabled",
              not driver.find_element(By.ID, "start").is_enabled()
              and not driver.find_element(By.ID, "target-set").is_enabled() and text("#access") == "read-only")
        seen = until(driver, lambda d: "set target_slip=0.25" in text("#actions"), 20, 0.2)
        check("the recorded operator actions replay with it", seen, text("#actions")[-300:])
        r = driver.execute_script("return hil.send({op: 'set', name: 'target_slip', value: 0.3})")
        check("a write to a replay is refused", not r.get("ok"), f"{r}")
    finally:
        driver.quit()
        stop_console(replay)
    return report()


if __name__ == "__main__":
    sys.exit(main())
