#!/usr/bin/env python3
"""Counts the frames on one interface (AF_PACKET, this network namespace only) and those that carry MARKER.

  sniff.py IFACE MARKER OUT     writes OUT.ready once listening, stops when OUT.stop appears (or after 120 s),
                                then writes "FRAMES HITS" to OUT
Used by the security tests (plaintext on lo) and the interop tests (RTPS frames on a second interface)."""
import os
import socket
import sys
import time

iface, marker, out = sys.argv[1], sys.argv[2].encode(), sys.argv[3]
s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.ntohs(0x0003))
s.bind((iface, 0))
s.settimeout(0.2)
frames = hits = 0
end = time.time() + 120
open(out + ".ready", "w").close()
while time.time() < end and not os.path.exists(out + ".stop"):
    try:
        f = s.recv(65535)
    except socket.timeout:
        continue
    frames += 1
    hits += marker in f
open(out, "w").write("%d %d\n" % (frames, hits))
