#!/usr/bin/env python3
"""Peers of bench/parse_speed.cpp: numpy.loadtxt and pandas.read_csv on the same CSV.

Usage: parse_speed_peers.py FILE ROWS REPEATS

Prints one line per peer, "NAME SECONDS CHECKSUM" (the best of REPEATS runs;
the checksum is the sum of all values, so the C++ side can see that every peer
read the same numbers), or "NAME unavailable REASON" when the module is
missing. Run by rotkit_bench_parse_speed in the same run as rotkit's reader.
"""
import sys
import time


def best_of(repeats, read):
    best = float("inf")
    total = 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        values = read()
        best = min(best, time.perf_counter() - start)
        total = float(values.sum())
    return best, total


def main():
    path, rows, repeats = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    try:
        import numpy as np
    except ImportError as e:
        print("numpy.loadtxt unavailable", e)
        return
    seconds, total = best_of(repeats, lambda: np.loadtxt(path, delimiter=",", dtype=np.float64))
    print("numpy.loadtxt", seconds, repr(total))
    try:
        import pandas as pd
    except ImportError as e:
        print("pandas.read_csv unavailable", str(e).replace(" ", "_"))
        return
    seconds, total = best_of(
        repeats, lambda: pd.read_csv(path, header=None, dtype="float64", float_precision="round_trip").to_numpy())
    print("pandas.read_csv(round_trip)", seconds, repr(total))
    seconds, total = best_of(repeats, lambda: pd.read_csv(path, header=None, dtype="float64").to_numpy())
    print("pandas.read_csv(default)", seconds, repr(total))


if __name__ == "__main__":
    main()
