#!/usr/bin/env python3
"""Make data/samples/broad_trial05_excerpt.csv from the BROAD trial 05 CSV.

BROAD (Laidig, Caruso, Cereatti, Seel, Data 6(7), 2021), CC-BY-4.0; the CSV
was converted from 05_undisturbed_slow_rotation_with_breaks_B.hdf5 (see
../shared/data/SOURCES.md). This script copies whole lines, unchanged, so the
excerpt has the same header and columns and reads with the same reader:

- rows [0, 100): the start of the first still segment, whose optical
  quaternion is NaN (the markers were not yet tracked);
- for each still segment [begin, end) of SOURCES.md, the last STILL rows with
  optical data, then MOTION rows of the rotation that follows (none after the
  last segment, which ends the recording; there the last 100 still rows have
  NaN optical data, as in the original).

The row's t_s keeps the original time, so sample index = round(t_s / 0.0035)
and the pieces are separated by time gaps (the still-segment detector splits
at gaps larger than 0.05 s). Usage:
  /usr/bin/python3 scripts/make_broad_sample.py [SOURCE.csv.gz] [OUTPUT.csv]
"""
import gzip
import sys

SEGMENTS = [(0, 10068), (19461, 21655), (28884, 35613), (42016, 44908), (51053, 59212)]
STILL = 900
MOTION = 200
HEAD = 100
LAST_OPTICAL = 58369  # trial 05: optical data is NaN from this sample to the end


def ranges():
    out = [(0, HEAD)]
    for k, (begin, end) in enumerate(SEGMENTS):
        if k + 1 < len(SEGMENTS):
            out.append((end - STILL, end + MOTION))
        else:
            out.append((LAST_OPTICAL - STILL, LAST_OPTICAL + 100))
    return out


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else \
        "../shared/data/broad/05_undisturbed_slow_rotation_with_breaks_B.csv.gz"
    dst = sys.argv[2] if len(sys.argv) > 2 else "data/samples/broad_trial05_excerpt.csv"
    with gzip.open(src, "rt", newline="") as f:
        lines = f.read().split("\n")
    header, rows = lines[0], [r for r in lines[1:] if r]
    assert len(rows) == 59212, len(rows)
    keep = ranges()
    with open(dst, "w", newline="") as out:
        out.write(header + "\n")
        for begin, end in keep:
            for row in rows[begin:end]:
                out.write(row + "\n")
    print(dst, ":", sum(e - b for b, e in keep), "rows from", keep)


if __name__ == "__main__":
    main()
