#!/usr/bin/python3
"""png_check.py W H COLOURS FILE... - each file a valid PNG of W x H px,
not blank (>= 2 % of its pixels not the background, >= 8 colours), with
each of the given colours (comma-separated #rrggbb, or "-") on at least
0.002 % of its pixels (within 40 per channel: lines are antialiased;
the legend's swatches alone make about that).
Prints one line per file; exit 1 if any fails."""
import sys

import numpy as np
from PIL import Image


def main():
    w, h = int(sys.argv[1]), int(sys.argv[2])
    want = [] if sys.argv[3] == "-" else [
        tuple(int(c[i:i + 2], 16) for i in (1, 3, 5)) for c in sys.argv[3].split(",")]
    bad = 0
    for path in sys.argv[4:]:
        why = []
        try:
            with open(path, "rb") as f:
                if f.read(8) != b"\x89PNG\r\n\x1a\n":
                    raise ValueError("not a PNG signature")
            im = Image.open(path)
            im.verify()
            im = Image.open(path).convert("RGB")
        except Exception as e:  # noqa: BLE001 - any reason it is no image
            print("FAIL %s: %s" % (path, e))
            bad += 1
            continue
        if im.size != (w, h):
            why.append("size %dx%d, expected %dx%d" % (im.width, im.height, w, h))
        a = np.asarray(im).reshape(-1, 3).astype(int)
        packed = a[:, 0] << 16 | a[:, 1] << 8 | a[:, 2]
        cols, counts = np.unique(packed, return_counts=True)
        top = int(cols[counts.argmax()])
        bg = np.array([top >> 16, (top >> 8) & 255, top & 255])
        ink = float((np.abs(a - bg).max(axis=1) > 8).mean())
        if ink < 0.02 or len(cols) < 8:
            why.append("blank: %.1f %% ink, %d colours" % (100 * ink, len(cols)))
        shares = []
        for c in want:
            s = float((np.abs(a - np.array(c)).max(axis=1) <= 40).mean())
            shares.append(s)
            if s < 0.00002:
                why.append("colour #%02x%02x%02x on %.3f %% of pixels" % (c + (100 * s,)))
        print("%s %s: %dx%d, %.1f %% ink, %d colours%s%s" % (
            "FAIL" if why else "ok", path, im.width, im.height, 100 * ink, len(cols),
            "".join(", %.2f %%" % (100 * s) for s in shares),
            ": " + "; ".join(why) if why else ""))
        bad += bool(why)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
