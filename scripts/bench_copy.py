#!/usr/bin/env python3
"""Reference points for the write stage (scripts/bench.sh): what copying a font's tables costs.

    python3 scripts/bench_copy.py FONT [FONT ...]

For each font (use a completed output, 65,535 glyphs): (a) raw copy: read the file, split it into
its tables, write them back with a fresh directory and checksums (the minimum any writer does);
(b) fontTools: decompile every table and compile it again (TTFont(...).save). Median of 3 runs.
"""
import io
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_hostile import read_sfnt, write_sfnt  # noqa: E402


def timed(fn, n=3):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def raw_copy(path):
    data = open(path, "rb").read()
    version, tables = read_sfnt(data)
    out = write_sfnt(version, tables)
    with open(os.devnull, "wb") as fh:
        fh.write(out)


def fonttools_copy(path):
    from fontTools.ttLib import TTFont

    f = TTFont(path, lazy=False)
    for t in f.keys():
        f[t]
    f.save(io.BytesIO())


for p in sys.argv[1:]:
    print("%s\t%d bytes\traw copy %.3f s\tfontTools load+save %.2f s" % (p, os.path.getsize(p), timed(lambda: raw_copy(p)), timed(lambda: fonttools_copy(p), 1)))
