#!/usr/bin/python3
"""journal_units.py DIR: the unit of every record in DIR/journal.bin, one a line, in file order.

Reads the layout include/journal.h states (a 40-byte header "GSJOURN2" whose last 4 bytes are the
CRC-32 of the 36 before them; records "GJCR" | u32 body length | body | u32 CRC-32 of the
body, the body starting with the u64 unit) and checks every CRC; exit 1 on a malformed file."""
import struct
import sys
import zlib

data = open(sys.argv[1] + "/journal.bin", "rb").read()
if data[:8] != b"GSJOURN2" or len(data) < 40:
    sys.exit(f"{sys.argv[1]}/journal.bin: not a gearsweep journal (format 2)")
if zlib.crc32(data[:36]) != struct.unpack_from("<I", data, 36)[0]:
    sys.exit(f"{sys.argv[1]}/journal.bin: header CRC mismatch")
pos = 40
while pos < len(data):
    magic, length = struct.unpack_from("<4sI", data, pos)
    body = data[pos + 8:pos + 8 + length]
    if magic != b"GJCR" or len(body) != length or pos + 12 + length > len(data):
        sys.exit(f"{sys.argv[1]}/journal.bin: torn or bad record at byte {pos}")
    (crc,) = struct.unpack_from("<I", data, pos + 8 + length)
    if zlib.crc32(body) != crc:
        sys.exit(f"{sys.argv[1]}/journal.bin: CRC mismatch at byte {pos}")
    print(struct.unpack_from("<Q", body)[0])
    pos += 12 + length
