#!/usr/bin/env python3
"""Writes the seed corpus of fuzz_readers (fixtures/fuzz/readers/) from the
demo's own reader fixtures (fixtures/demo/): each file prefixed with the
byte that makes fuzz_readers.c give it the matching file name, plus a few
raw inputs of the wrong length, and some of them gzip-compressed (the
readers inflate a gzip file first)."""
import gzip
import os

root = os.path.join(os.path.dirname(__file__), "..", "..")
src = os.path.join(root, "fixtures", "demo")
out = os.path.join(root, "fixtures", "fuzz", "readers")
os.makedirs(out, exist_ok=True)
by_ext = {".nrrd": 2, ".nhdr": 3, ".mhd": 4, ".mha": 5, ".slc": 6}
count = 0
for name in sorted(os.listdir(src)):
    ext = os.path.splitext(name)[1]
    if ext not in by_ext:
        continue
    with open(os.path.join(src, name), "rb") as f:
        data = f.read()
    with open(os.path.join(out, name + ".seed"), "wb") as f:
        f.write(bytes([by_ext[ext]]) + data)
    count += 1
raws = {"raw_exact": bytes([0]) + bytes(range(24)), "raw_short": bytes([0]) + bytes(23),
        "raw_long": bytes([0]) + bytes(25), "raw_int16": bytes([1]) + bytes(16),
        "raw_hinted_be": bytes([7]) + bytes(range(24))}
for name, data in raws.items():
    with open(os.path.join(out, name + ".seed"), "wb") as f:
        f.write(data)
    count += 1
# gzip files (mtime 0, so the seeds do not change from run to run)
for name, picker, path in (("gz_raw_exact", 0, None), ("gz_attached_be.nrrd", 2, "attached_be.nrrd"),
                           ("gz_tiny_rle.slc", 6, "tiny_rle.slc")):
    if path is None:
        data = bytes(range(24))
    else:
        with open(os.path.join(src, path), "rb") as f:
            data = f.read()
    with open(os.path.join(out, name + ".seed"), "wb") as f:
        f.write(bytes([picker]) + gzip.compress(data, mtime=0))
    count += 1
print("wrote %d seeds to %s" % (count, out))
