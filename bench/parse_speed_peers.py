#!/usr/bin/env python3
"""Peers of bench/parse_speed.cpp: numpy.loadtxt and pandas.read_csv on the same file.

Usage: parse_speed_peers.py FILE ROWS REPEATS [comma|space]

Prints one line per peer, "NAME SECONDS CHECKSUM" (the median of REPEATS runs;
the checksum is the sum of all values, so the C++ side can see that every peer
read the same numbers), or "NAME unavailable REASON" when the module is
missing. The delimiter is a comma (csv) or white space (xyz, TUM, KITTI). Run
by rotkit_bench_parse_speed in the same run as rotkit's readers.
"""
import statistics
import sys
import time


def median_of(repeats, read):
    times = []
    total = 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        values = read()
        times.append(time.perf_counter() - start)
        total = float(values.sum())
    return statistics.median(times), total


def main():
    path, rows, repeats = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    comma = len(sys.argv) < 5 or sys.argv[4] == "comma"
    try:
        import numpy as np
    except ImportError as e:
        print("numpy.loadtxt unavailable", e)
        return
    delimiter = "," if comma else None  # None: any white space
    seconds, total = median_of(repeats, lambda: np.loadtxt(path, delimiter=delimiter, dtype=np.float64))
    print("numpy.loadtxt", seconds, repr(total))
    try:
        import pandas as pd
    except ImportError as e:
        print("pandas.read_csv unavailable", str(e).replace(" ", "_"))
        return
    # r"\s+" is pandas' C-engine spelling of "any white space".
    sep = "," if comma else r"\s+"
    seconds, total = median_of(
        repeats,
        lambda: pd.read_csv(path, sep=sep, header=None, dtype="float64", float_precision="round_trip").to_numpy())
    print("pandas.read_csv(round_trip)", seconds, repr(total))
    seconds, total = median_of(repeats, lambda: pd.read_csv(path, sep=sep, header=None, dtype="float64").to_numpy())
    print("pandas.read_csv(default)", seconds, repr(total))


if __name__ == "__main__":
    main()
