#!/usr/bin/env python3
"""strip_channel.py IN OUT CHANNEL - copy an LCM log without CHANNEL's events
(a recording with its MOCAP_CALIBRATION taken out: a rig nobody measured)."""
import struct
import sys

src, dst, channel = sys.argv[1], sys.argv[2], sys.argv[3].encode()
with open(src, 'rb') as f, open(dst, 'wb') as out:
    while True:
        h = f.read(28)
        if len(h) < 28:
            break
        cl, dl = struct.unpack('>II', h[20:28])
        ch = f.read(cl)
        data = f.read(dl)
        if ch != channel:
            out.write(h + ch + data)
