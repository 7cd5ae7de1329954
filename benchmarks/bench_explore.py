"""Load test of ``walkassist explore``: design updates from concurrent clients on the loopback address.

Run: ``python benchmarks/bench_explore.py [RUN ...] [--clients 4] [--updates 500] [--gait ID]``.

Starts ``walkassist explore RUN --no-browser`` (default RUN: a synthetic study made in a temporary
folder, two seeded Fourier-series gaits of :mod:`walkassist.gait.data.synthetic` at 1.1 and 1.3 m/s
with 101 frames, as a study lays them out) on 127.0.0.1 and a free port, and sends ``--updates``
design updates in all (``POST /api/evaluate``, the request the page sends for every slider move
and drag step; every fourth one a drag) from ``--clients`` threads, each on its own keep-alive
connection as a browser tab has, with seeded random designs over the whole design space. After
a warm-up of 10 updates per client it prints the median, 95th percentile and largest latency,
the server's CPU time per update (what the latency is made of when the machine is busy with other
work), the failed requests and the server's resident memory before and after. Targets
(docs/explore.md): median < 50 ms, 95th percentile < 150 ms, no failed request, memory flat.
Bounded: a fixed number of requests, each with a 60 s timeout, to 127.0.0.1 only.
"""

import argparse
import http.client
import os
import json
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from walkassist import HumanModel
from walkassist.gait.data.synthetic import synthetic_gait


def make_synthetic_study(root: Path) -> Path:
    model = HumanModel()
    for speed in (1.1, 1.3):
        synthetic_gait(model, speed, frames=101, seed=1).save(root / f"gait_{speed:.2f}")
    return root


def memory_mib(pid: int) -> float:
    return int(re.search(r"VmRSS:\s+(\d+)", Path(f"/proc/{pid}/status").read_text()).group(1)) / 1024


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far, s (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def client(port: int, gait: str, seed: int, count: int, frames: int, out: list) -> None:
    """``count`` design updates on one keep-alive connection; appends ``(status, seconds)``."""
    rng = np.random.default_rng(seed)
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    for n in range(count):
        row = rng.uniform([0.0, -0.05, 0.0, -0.05, -1.0, 0.0], [1.0, 0.05, 1.0, 0.05, 1.0, 20000.0])
        payload = {"gait": gait, "design": dict(zip(("u1", "v1_m", "u2", "v2_m", "d_s", "stiffness_N_per_m"),
                                                    row.tolist()))}
        if n % 4 == 3:
            payload["drag"] = {"end": 1 + n % 2, "leg": "r", "frame": int(rng.integers(frames)),
                               "x_m": float(rng.uniform(-0.3, 2.0)), "y_m": float(rng.uniform(0.0, 1.6))}
        start = time.perf_counter()
        try:
            connection.request("POST", "/api/evaluate", json.dumps(payload), {"Content-Type": "application/json"})
            response = connection.getresponse()
            ok = response.status == 200 and "reduction_pct" in json.loads(response.read())
        except (OSError, http.client.HTTPException, ValueError):
            ok = False
            connection.close()
            connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
        out.append((ok, time.perf_counter() - start))
    connection.close()


def burst(port: int, gait: str, clients: int, per_client: int, frames: int, seed: int) -> list:
    results: list = []
    threads = [threading.Thread(target=client, args=(port, gait, seed + c, per_client, frames, results))
               for c in range(clients)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="*", type=Path, help="study, gait or placement folders (default: synthetic)")
    parser.add_argument("--clients", type=int, default=4)
    parser.add_argument("--updates", type=int, default=500, help="design updates in all")
    parser.add_argument("--gait", default=None, help="gait id to load (default: the catalogue's first)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        runs = args.runs or [make_synthetic_study(Path(tmp) / "study")]
        process = subprocess.Popen([sys.executable, "-m", "walkassist.cli", "explore", *map(str, runs),
                                    "--designs", str(Path(tmp) / "designs"), "--no-browser"],
                                   stdout=subprocess.PIPE, text=True)
        try:
            line = process.stdout.readline()
            port = int(re.search(r"http://127\.0\.0\.1:(\d+)/", line).group(1))
            connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
            connection.request("GET", "/api/catalogue")
            catalogue = json.loads(connection.getresponse().read())
            gait = args.gait or catalogue["gaits"][0]["id"]
            connection.request("POST", "/api/gait", json.dumps({"gait": gait}), {"Content-Type": "application/json"})
            frames = json.loads(connection.getresponse().read())["frames"]
            connection.close()
            burst(port, gait, args.clients, 10, frames, seed=1000)
            before, cpu_before = memory_mib(process.pid), cpu_seconds(process.pid)
            start = time.perf_counter()
            results = burst(port, gait, args.clients, args.updates // args.clients, frames, seed=0)
            wall = time.perf_counter() - start
            after, cpu = memory_mib(process.pid), cpu_seconds(process.pid) - cpu_before
        finally:
            process.send_signal(signal.SIGINT)
            process.wait(timeout=30)
    latency = np.array([seconds for _, seconds in results]) * 1000.0
    failed = sum(not ok for ok, _ in results)
    print(f"walkassist explore, {len(results)} design updates from {args.clients} clients on 127.0.0.1 "
          f"(gait {gait}, {frames} frames), {wall:.1f} s wall, {len(results) / wall:.0f} updates/s")
    print(f"latency: median {np.median(latency):.1f} ms (target < 50), 95th percentile "
          f"{np.percentile(latency, 95):.1f} ms (target < 150), largest {latency.max():.1f} ms")
    print(f"server CPU time {1000 * cpu / len(results):.1f} ms per update; failed requests: {failed}; "
          f"server memory {before:.1f} MiB -> {after:.1f} MiB ({after - before:+.1f} MiB)")


if __name__ == "__main__":
    main()
