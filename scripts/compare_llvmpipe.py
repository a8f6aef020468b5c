#!/usr/bin/env python3
"""Run protok and Mesa's llvmpipe on the same benchmark workloads, interleaved, and print the
ratio table (protok time / llvmpipe time; below 1.0 means protok is faster).

Usage: scripts/compare_llvmpipe.py [--anchor DIR] [--rounds N] [--frames N] [--threads 1 2] [--single]
       [--bound] [--protok BIN]
The anchor DIR holds llvmpipe's bench.py (run its setup.sh once first). protok must be built:
cargo build --release -p protok-cli.
Thread counts are as the two benches define them: protok's N workers plus the calling thread
(which sets up batches and takes tiles beside them), llvmpipe's N rasterizer threads plus the
calling thread (vertex processing and binning). `--single` adds rows with one thread each:
protok with one worker and no overlap (`--threads 1 --no-overlap`: the calling thread waits),
llvmpipe with LP_NUM_THREADS=0 (everything on the calling thread); its rows say "single".
For each thread count and workload the two run alternately, `--rounds` times, and which of the
two runs first swaps every round (protok then llvmpipe, llvmpipe then protok, ...): a fixed
order was measured to favour the first binary by a few percent. The reported ratio is the median
of the per-round ratios, because these machines drift by 1.3-1.6x over minutes.
With 2 threads and `--single`, the scaling efficiency (2-thread speed-up over the single row,
divided by 2) follows the table. `--bound` also times a streaming write (`memset` on one core,
median of 9) of the bytes fill and blend write a frame, and prints protok's fill and blend
times as multiples of it: how close they come to this machine's memory-bandwidth bound.
"""
import argparse, ctypes, json, os, statistics, subprocess, sys, platform, datetime, time

WORKLOADS = ["fill", "tris", "phong_tex", "shadow", "blend"]  # the ones bench.py runs
# protok workloads that do a peer workload's work another way: (protok name, peer name).
VARIANTS = {"phong_tex_wgsl": "phong_tex", "phong_tex_wgsl_interp": "phong_tex"}
# Bytes a frame writes, for the streaming-write bound: fill's 8 layers of 1920x1080 write colour
# (RGBA8) and depth (a 32-bit word a pixel); blend's 8 layers write colour only.
FRAME_BYTES = {"fill": 8 * 1920 * 1080 * (4 + 4), "blend": 8 * 1920 * 1080 * 4}
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_json(cmd, env=None):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env).stdout
    return [json.loads(l) for l in out.splitlines() if l.startswith("{")]


def streaming_write_ms(nbytes, reps=9):
    """Median time of a `memset` over `nbytes` (the buffer touched once before, so that no page
    fault is timed)."""
    buf = ctypes.create_string_buffer(nbytes)
    ctypes.memset(buf, 1, nbytes)
    times = []
    for r in range(reps):
        t0 = time.perf_counter()
        ctypes.memset(buf, r & 0xFF, nbytes)
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--anchor", default=os.path.join(ROOT, "..", "shared", "anchors", "llvmpipe"))
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--only", action="append", choices=WORKLOADS + list(VARIANTS))
    ap.add_argument("--single", action="store_true",
                    help="also one thread each: protok --threads 1 --no-overlap, llvmpipe --threads 0")
    ap.add_argument("--protok", default=os.path.join(ROOT, "target", "release", "protok"),
                    help="the protok binary to run (default: the release build)")
    ap.add_argument("--bound", action="store_true",
                    help="also time a streaming write of fill's and blend's bytes a frame")
    a = ap.parse_args()
    protok = a.protok
    bench_py = os.path.join(a.anchor, "bench.py")
    names = a.only or WORKLOADS
    rows = []
    modes = [(str(t), ["--threads", str(t)], str(t)) for t in a.threads]
    if a.single:
        modes.append(("single", ["--threads", "1", "--no-overlap"], "0"))
    for t, ours_args, peer_threads in modes:
        for n in names:
            ratios, ours, peers = [], [], []
            cmds = {"protok": [protok, "bench", "--json", "--workload", n, *ours_args,
                               "--frames", str(a.frames)],
                    "llvmpipe": [sys.executable, bench_py, "--threads", peer_threads,
                                 "--only", VARIANTS.get(n, n), "--frames", str(a.frames)]}
            for r in range(a.rounds):
                order = ["protok", "llvmpipe"] if r % 2 == 0 else ["llvmpipe", "protok"]
                got = {who: run_json(cmds[who])[0] for who in order}
                p, l = got["protok"], got["llvmpipe"]
                ours.append(p["median_ms"]); peers.append(l["median_ms"])
                ratios.append(p["median_ms"] / l["median_ms"])
            rows.append((t, n, statistics.median(ours), statistics.median(peers), statistics.median(ratios)))
            print(json.dumps({"threads": t, "name": n, "protok_ms": rows[-1][2],
                              "llvmpipe_ms": rows[-1][3], "ratio": round(rows[-1][4], 3)}), flush=True)
    print()
    print(f"{datetime.date.today()} on {platform.node()} ({os.cpu_count()} cores), "
          f"{a.rounds} interleaved rounds of {a.frames} frames")
    print("| threads | workload | protok ms | llvmpipe ms | ratio |")
    print("|---:|---|---:|---:|---:|")
    for t, n, o, p, r in rows:
        print(f"| {t} | {n} | {o:.1f} | {p:.1f} | {r:.2f} |")
    ours = {(t, n): o for t, n, o, _, _ in rows}
    eff = [f"{n} {ours['single', n] / ours['2', n] / 2:.2f}" for n in names
           if ("2", n) in ours and ("single", n) in ours]
    if eff:
        print()
        print("Scaling efficiency (single-row time / 2-thread time / 2): " + ", ".join(eff))
    if a.bound:
        print()
        label = lambda t: t if t == "single" else f"{t} threads"
        for n, nbytes in FRAME_BYTES.items():
            bound = streaming_write_ms(nbytes)
            times = ", ".join(f"{label(t)} {o / bound:.1f}x" for (t, m), o in ours.items() if m == n)
            print(f"{n}: streaming write of {nbytes / 1e6:.1f} MB {bound:.2f} ms; protok {times or '-'}")


if __name__ == "__main__":
    main()
