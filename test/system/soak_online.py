#!/usr/bin/env python3
"""make soak: the square repeated for --minutes (default 10) under the supervisor (ports
7884/7885), config/system.ini as shipped ([online] enabled), while one of the two cameras is
bumped by 3 cm and 3 deg at random times (every 25 to 70 s, seeded: --seed): 30 mm along world
y and 3 deg about world z, the signs chosen to bring the camera back towards where it started
(it alternates about its true pose instead of walking away). Passes when the task completes (no
fault: a fault ends the task), every touch station within 1 mm TRUE error (SIM_TRUTH) and
every move within the demo's bound. Prints the figures (stations, worst touch error, bumps,
online updates and rollbacks, the final calibration error against the true cameras) and writes
them with the bump times to build/soak/soak.json. Not part of 'make test' (docs/system.md)."""
import argparse
import json
import math
import os
import random
import re
import subprocess
import sys
import threading
import time

import helpers as H
import realsys

PORT = 7884
SQUARE_S = 17.0          # one round of the square, s (7 stations): sets the repeat count


def bumper(url, stop, rng, log, started):
    """Bumps a random camera every 25-70 s once the task runs, until stop is set."""
    offset = [0, 0]      # each camera's bumps so far, in units of (30 mm, 3 deg)
    started.wait()
    while not stop.wait(rng.uniform(25.0, 70.0)):
        cam = rng.randrange(2)
        sign = -1 if offset[cam] > 0 else 1
        offset[cam] += sign
        argv = ["perturb", "move", "--camera", str(cam), "--dp", "0", str(30 * sign), "0",
                "--rot", "0", "0", str(3 * sign), "--lcm-url", url]
        r = H.handeye(*argv, timeout=30)
        log.append({"t_s": round(time.monotonic() - started.t0, 1), "camera": cam,
                    "dp_mm": [0, 30 * sign, 0], "rot_deg": [0, 0, 3 * sign],
                    "ok": r.returncode == 0})
        print(f"soak: bump {len(log)}: camera {cam} by {30 * sign} mm / {3 * sign} deg "
              f"({'sent' if r.returncode == 0 else 'NOT SENT: ' + r.stderr.strip()})", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    d = os.path.join(H.BUILD, "soak")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(H.ROOT, "config", "tasks", "square.task")) as f:
        task = f.read()
    reps = max(1, math.ceil(a.minutes * 60 / SQUARE_S))
    task = re.sub(r"^repeat\s+\d+", f"repeat {reps}", task, count=1, flags=re.M)
    task_path = os.path.join(d, "soak.task")
    with open(task_path, "w") as f:
        f.write(task)
    cfg = realsys.write_config(d, PORT)
    url = f"udpm://239.255.76.67:{PORT}?ttl=0"
    out = os.path.join(d, "out")
    argv = [os.path.join(H.ROOT, "tools", "handeye"), "demo", "--config", cfg, "--task",
            task_path, "--out", out, "--strict", "--run-dir", os.path.join(d, "run"),
            "--task-timeout", str(a.minutes * 60 * 3 + 120)]
    env = dict(os.environ, PYTHONPATH=os.path.join(H.ROOT, "tools"))
    stop, started, bumps = threading.Event(), threading.Event(), []
    rng = random.Random(a.seed)
    th = threading.Thread(target=bumper, args=(url, stop, rng, bumps, started), daemon=True)
    th.start()
    t0 = time.monotonic()
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    for line in p.stdout:
        if "station" in line or "bump" in line or "online" in line or "note" in line:
            print(line.rstrip(), flush=True)
        if "task sent as request" in line and not started.is_set():
            started.t0 = time.monotonic()
            started.set()
    p.wait()
    stop.set()
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    touches = [st for st in s["stations"] if "touch" in st["name"]]
    worst = max((st["true_error_mm"] or 99.0 for st in touches), default=None)
    on = s.get("calibration_online", {})
    fig = {"minutes": round((time.monotonic() - t0) / 60, 1), "repeat": reps,
           "completed": s["completed"], "stations": len(s["stations"]), "touch_stations":
           len(touches), "worst_touch_error_mm": worst,
           "worst_move_s": max((st["move_time_s"] for st in touches), default=None),
           "bumps": bumps, "online_updates": on.get("updates"), "online_rollbacks":
           on.get("rollbacks"), "final_calibration": on.get("cameras"), "notes": s["notes"],
           "demo_exit": p.returncode}
    with open(os.path.join(d, "soak.json"), "w") as f:
        json.dump(fig, f, indent=1)
    print(f"soak: {fig['minutes']} min, {fig['stations']} stations ({fig['touch_stations']} "
          f"touches, worst {worst} mm), {len(bumps)} bumps, online {fig['online_updates']} "
          f"updates, {fig['online_rollbacks']} rollbacks; demo exit {p.returncode}")
    ok = p.returncode == 0 and s["completed"] and worst is not None and worst < 1.0 and bumps
    print("soak: " + ("PASSED" if ok else "FAILED") + f" (figures in {d}/soak.json)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
