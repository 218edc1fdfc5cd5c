#!/usr/bin/python3
"""Watches a running DepthNodelet for the soak of docs/PERFORMANCE.md (scripts/soak_nodelet.sh).

Subscribes to the depth image without deserialising it (rospy.AnyMsg: the header stamp is read from the
raw bytes), so the monitor costs little CPU; reads the nodelet's /diagnostics; samples the resident
memory (VmRSS) of the nodelet manager process every --interval seconds. Writes one CSV row per
sample and a JSON summary, and prints the summary.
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


def find_pid(name_arg):
    """PID of the process whose command line holds `name_arg` (e.g. __name:=depth_manager)."""
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                args = f.read().split(b"\0")
        except OSError:
            continue
        if name_arg.encode() in args:
            return int(pid)
    return None


def rss_mb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"no VmRSS for pid {pid}")


class Monitor:
    def __init__(self):
        self.lock = threading.Lock()
        self.frames = 0
        self.latencies = []
        self.diag = {}

    def on_depth(self, msg):
        # std_msgs/Header serialises as seq (uint32), stamp secs (uint32), stamp nsecs (uint32).
        _, secs, nsecs = struct.unpack_from("<III", msg._buff, 0)
        latency = time.time() - (secs + nsecs * 1e-9)
        with self.lock:
            self.frames += 1
            self.latencies.append(latency)

    def on_diag(self, msg):
        for st in msg.status:
            if "pose_aware_depth" in st.name:
                with self.lock:
                    self.diag = {kv.key: kv.value for kv in st.values}
                    self.diag["_level"] = int.from_bytes(st.level, "little") if isinstance(st.level, bytes) else int(st.level)
                    self.diag["_message"] = st.message

    def take(self):
        with self.lock:
            f, lat, d = self.frames, self.latencies, dict(self.diag)
            self.frames, self.latencies = 0, []
        return f, lat, d


def median(v):
    s = sorted(v)
    return s[len(s) // 2] if s else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--depth-topic", default="/camera/depth/image")
    ap.add_argument("--manager-name", default="depth_manager", help="__name of the nodelet manager process")
    ap.add_argument("--seconds", type=float, default=600.0, help="how long to watch, s")
    ap.add_argument("--interval", type=float, default=10.0, help="seconds between samples")
    ap.add_argument("--warmup", type=float, default=20.0, help="seconds before the first sample")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--json", required=True)
    a = ap.parse_args(rospy.myargv()[1:])

    rospy.init_node("soak_monitor", anonymous=True, disable_signals=True)
    mon = Monitor()
    rospy.Subscriber(a.depth_topic, rospy.AnyMsg, mon.on_depth, queue_size=2)
    rospy.Subscriber("/diagnostics", DiagnosticArray, mon.on_diag, queue_size=10)
    pid = None
    deadline = time.time() + 60.0
    while pid is None and time.time() < deadline:
        pid = find_pid(f"__name:={a.manager_name}")
        time.sleep(0.5)
    if pid is None:
        sys.exit(f"soak_monitor: no process with __name:={a.manager_name} within 60 s; is the launch running?")
    time.sleep(a.warmup)
    mon.take()
    rows = []
    t0 = time.time()
    with open(a.csv, "w") as out:
        out.write("t_s,rss_mb,depth_hz,latency_ms_median,latency_ms_max,input_rate_hz,frames_received,"
                  "frames_published,frames_dropped,inference_latency_ms,overhead_ms,diag_level\n")
        while time.time() - t0 < a.seconds:
            time.sleep(a.interval)
            try:
                rss = rss_mb(pid)
            except (OSError, RuntimeError) as e:
                sys.exit(f"soak_monitor: the manager (pid {pid}) is gone: {e}")
            frames, lat, d = mon.take()
            row = dict(t_s=round(time.time() - t0, 1), rss_mb=round(rss, 2), depth_hz=round(frames / a.interval, 2),
                       latency_ms_median=round(1e3 * median(lat), 1), latency_ms_max=round(1e3 * max(lat or [float("nan")]), 1),
                       input_rate_hz=d.get("input_rate_hz", ""), frames_received=d.get("frames_received", ""),
                       frames_published=d.get("frames_published", ""), frames_dropped=d.get("frames_dropped", ""),
                       inference_latency_ms=d.get("inference_latency_ms", ""), overhead_ms=d.get("overhead_ms", ""),
                       diag_level=d.get("_level", ""))
            rows.append(row)
            out.write(",".join(str(row[k]) for k in row) + "\n")
            out.flush()
            print(f"soak {row['t_s']:7.1f} s  RSS {row['rss_mb']:8.2f} MB  depth {row['depth_hz']:5.2f} Hz  "
                  f"latency {row['latency_ms_median']:6.1f} ms  dropped {row['frames_dropped']}", flush=True)
    if len(rows) < 2:
        sys.exit("soak_monitor: fewer than two samples; raise --seconds")
    rss = [r["rss_mb"] for r in rows]
    half = len(rows) // 2
    n = len(rows)
    ts = [r["t_s"] for r in rows]
    mt, mr = sum(ts) / n, sum(rss) / n
    slope = sum((t - mt) * (r - mr) for t, r in zip(ts, rss)) / max(1e-9, sum((t - mt) ** 2 for t in ts))
    hz = [r["depth_hz"] for r in rows]
    summary = dict(samples=n, seconds=ts[-1], rss_first_mb=rss[0], rss_last_mb=rss[-1], rss_min_mb=min(rss),
                   rss_max_mb=max(rss), rss_mean_first_half_mb=round(sum(rss[:half]) / half, 2),
                   rss_mean_second_half_mb=round(sum(rss[half:]) / (n - half), 2),
                   rss_slope_mb_per_min=round(slope * 60.0, 4), depth_hz_mean=round(sum(hz) / n, 2),
                   depth_hz_min=min(hz), latency_ms_median=median([r["latency_ms_median"] for r in rows]),
                   last_diagnostics={k: v for k, v in rows[-1].items() if k not in ("t_s", "rss_mb", "depth_hz")})
    with open(a.json, "w") as f:
        json.dump(summary, f, indent=2)
    print(json.dumps(summary, indent=2))
    rospy.signal_shutdown("done")


if __name__ == "__main__":
    main()
