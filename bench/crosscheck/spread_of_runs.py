#!/usr/bin/python3
"""Runs rotkit_bench_estimate several times and prints, for every row of its
speed tables, the spread of its median over the runs, and how many runs met
the QUEST target (< 300 ns for 10 observations).

    /usr/bin/python3 bench/crosscheck/spread_of_runs.py BUILD/bench/rotkit_bench_estimate [--runs 10] [--quick]
    /usr/bin/python3 bench/crosscheck/spread_of_runs.py --logs run1.txt run2.txt ...   (saved outputs)
"""
import argparse
import re
import subprocess

ROW = re.compile(r"^  (\S.*?)\s{2,}(warm|cold|default)\s+([\d.]+)\s.*\s([\d.]+)\s*$")


def parse(text):
    rows, table = [], None
    for line in text.splitlines():
        if line.startswith("Point-set fit"):
            table = "fit ns/point"
        elif line.startswith("Wahba solve"):
            table = "wahba ns"
        m = ROW.match(line)
        if m and table:
            rows.append((table, m.group(1), m.group(2), float(m.group(3)), float(m.group(4))))
    met = re.search(r"quest (meets|MISSES) the 300 ns target", text)
    return rows, met.group(1) == "meets" if met else None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("program", nargs="?")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--logs", nargs="*")
    a = ap.parse_args()
    if a.logs:
        texts = [open(p).read() for p in a.logs]
    else:
        cmd = [a.program] + (["--quick"] if a.quick else [])
        texts = [subprocess.run(cmd, capture_output=True, text=True, check=True).stdout for _ in range(a.runs)]
    table, met = {}, []
    for text in texts:
        rows, ok = parse(text)
        met.append(ok)
        for t, name, state, value, ratio in rows:
            table.setdefault((t, name, state), []).append((value, ratio))
    print("over %d runs: median [min .. max] of each row's per-run median, and of its ratio" % len(texts))
    for (t, name, state), v in table.items():
        values = sorted(x for x, _ in v)
        ratios = sorted(r for _, r in v)
        print("  %-13s %-36s %-7s %10.4g [%.4g .. %.4g]   ratio %7.2f [%.2f .. %.2f]" %
              (t, name, state, values[len(values) // 2], values[0], values[-1], ratios[len(ratios) // 2],
               ratios[0], ratios[-1]))
    print("quest < 300 ns in %d of %d runs" % (sum(1 for m in met if m), len(met)))


if __name__ == "__main__":
    main()
