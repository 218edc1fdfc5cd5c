#!/usr/bin/python3
"""Watches several DepthNodelets for the load report of docs/PERFORMANCE.md (scripts/load_two_cameras.sh).

Per camera namespace NS it subscribes NS/color/image_raw and NS/depth/image without deserialising them
(rospy.AnyMsg: the header stamp is read from the raw bytes) and reads the nodelets' /diagnostics. The
latency of a depth image is its arrival here minus the arrival here of the input image with the same
stamp (both through the same loopback TCP, so it is the nodelet's receive-to-publish time plus the
difference of two deliveries). Replayed bags keep their recorded stamps, which is why the latency is not
taken against the stamp itself; with a live camera the two agree up to the camera's own delay.
Every --interval seconds it samples the manager's VmRSS; at the end it prints and writes per camera the
depth rate, latency p50 / p99 and the drop count, and the memory trend.
"""
import argparse
import json
import os
import struct
import sys
import threading
import time

import rospy
from diagnostic_msgs.msg import DiagnosticArray

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from soak_monitor import find_pid, rss_mb  # noqa: E402


def stamp_of(msg):
    # std_msgs/Header serialises as seq (uint32), stamp secs (uint32), stamp nsecs (uint32).
    _, secs, nsecs = struct.unpack_from("<III", msg._buff, 0)
    return (secs, nsecs)


def percentile(v, q):
    if not v:
        return float("nan")
    s = sorted(v)
    return s[min(len(s) - 1, int(round(q / 100.0 * (len(s) - 1))))]


class Camera:
    def __init__(self, ns):
        self.ns = ns
        self.lock = threading.Lock()
        self.arrived = {}       # stamp -> wall time of the input's arrival (a bag loop overwrites it)
        self.inputs = 0
        self.depths = 0
        self.latencies = []     # s, all of them after the warm-up
        self.window_depths = 0
        self.diag = {}
        rospy.Subscriber(ns + "/color/image_raw", rospy.AnyMsg, self.on_input, queue_size=5)
        rospy.Subscriber(ns + "/depth/image", rospy.AnyMsg, self.on_depth, queue_size=5)

    def on_input(self, msg):
        now = time.time()
        with self.lock:
            self.arrived[stamp_of(msg)] = now
            self.inputs += 1
            if len(self.arrived) > 2000:  # bounded: keep the newest stamps only
                for k in sorted(self.arrived, key=self.arrived.get)[:1000]:
                    del self.arrived[k]

    def on_depth(self, msg):
        now = time.time()
        with self.lock:
            t = self.arrived.get(stamp_of(msg))
            self.depths += 1
            self.window_depths += 1
            if t is not None:
                self.latencies.append(now - t)

    def reset(self):
        with self.lock:
            self.inputs = self.depths = self.window_depths = 0
            self.latencies = []

    def take_window(self):
        with self.lock:
            n, self.window_depths = self.window_depths, 0
            return n, dict(self.diag)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cameras", default="/cam1,/cam2", help="camera namespaces, comma-separated")
    ap.add_argument("--manager-name", default="load_manager", help="__name of the nodelet manager process")
    ap.add_argument("--seconds", type=float, default=600.0, help="how long to watch, s")
    ap.add_argument("--interval", type=float, default=10.0, help="seconds between samples")
    ap.add_argument("--warmup", type=float, default=20.0, help="seconds before the measurement starts")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--json", required=True)
    a = ap.parse_args(rospy.myargv()[1:])

    rospy.init_node("load_monitor", anonymous=True, disable_signals=True)
    cams = [Camera(ns) for ns in a.cameras.split(",")]
    by_node = {c.ns.strip("/") + "/pose_aware_depth: pose_aware_depth": c for c in cams}

    def on_diag(msg):
        for st in msg.status:
            c = by_node.get(st.name)
            if c is not None:
                with c.lock:
                    c.diag = {kv.key: kv.value for kv in st.values}
    rospy.Subscriber("/diagnostics", DiagnosticArray, on_diag, queue_size=10)

    pid = None
    deadline = time.time() + 60.0
    while pid is None and time.time() < deadline:
        pid = find_pid(f"__name:={a.manager_name}")
        time.sleep(0.5)
    if pid is None:
        sys.exit(f"load_monitor: no process with __name:={a.manager_name} within 60 s; is the launch running?")
    time.sleep(a.warmup)
    start_diag = {}
    for c in cams:
        c.reset()
        c.take_window()
        start_diag[c.ns] = dict(c.diag)
    rows = []
    t0 = time.time()
    with open(a.csv, "w") as out:
        cols = ["t_s", "rss_mb"] + [f"{c.ns.strip('/')}_{k}" for c in cams for k in ("depth_hz", "frames_dropped")]
        out.write(",".join(cols) + "\n")
        while time.time() - t0 < a.seconds:
            time.sleep(a.interval)
            try:
                rss = rss_mb(pid)
            except (OSError, RuntimeError) as e:
                sys.exit(f"load_monitor: the manager (pid {pid}) is gone: {e}")
            row = [round(time.time() - t0, 1), round(rss, 2)]
            line = f"load {row[0]:7.1f} s  RSS {rss:8.2f} MB"
            for c in cams:
                n, d = c.take_window()
                row += [round(n / a.interval, 2), d.get("frames_dropped", "")]
                line += f"  {c.ns}: {n / a.interval:5.2f} Hz, dropped {d.get('frames_dropped', '?')}"
            rows.append(row)
            out.write(",".join(str(v) for v in row) + "\n")
            out.flush()
            print(line, flush=True)
    elapsed = time.time() - t0
    if len(rows) < 2:
        sys.exit("load_monitor: fewer than two samples; raise --seconds")
    ts = [r[0] for r in rows]
    rss = [r[1] for r in rows]
    n = len(rows)
    mt, mr = sum(ts) / n, sum(rss) / n
    slope = sum((t - mt) * (r - mr) for t, r in zip(ts, rss)) / max(1e-9, sum((t - mt) ** 2 for t in ts))
    half = n // 2
    summary = dict(seconds=round(elapsed, 1), samples=n, cameras={},
                   rss_first_mb=rss[0], rss_last_mb=rss[-1], rss_min_mb=min(rss), rss_max_mb=max(rss),
                   rss_mean_first_half_mb=round(sum(rss[:half]) / half, 2),
                   rss_mean_second_half_mb=round(sum(rss[half:]) / (n - half), 2),
                   rss_slope_mb_per_min=round(slope * 60.0, 4))
    for c in cams:
        with c.lock:
            lat = list(c.latencies)
            inputs, depths, d = c.inputs, c.depths, dict(c.diag)
        d0 = start_diag[c.ns]

        def delta(k):
            try:
                return int(float(d[k])) - int(float(d0.get(k, 0)))
            except (KeyError, ValueError):
                return None
        summary["cameras"][c.ns] = dict(
            input_hz=round(inputs / elapsed, 2), depth_hz=round(depths / elapsed, 2),
            latency_ms_p50=round(1e3 * percentile(lat, 50), 1), latency_ms_p99=round(1e3 * percentile(lat, 99), 1),
            latency_samples=len(lat), frames_received=delta("frames_received"),
            frames_published=delta("frames_published"), frames_dropped=delta("frames_dropped"),
            inference_latency_ms_last=d.get("inference_latency_ms"), inputs_seen_by_monitor=inputs,
            depths_seen_by_monitor=depths)
    with open(a.json, "w") as f:
        json.dump(summary, f, indent=2)
    print(json.dumps(summary, indent=2))
    rospy.signal_shutdown("done")


if __name__ == "__main__":
    main()
