#!/usr/bin/python3
"""plot_check.py — is a figure file what plot.py promised?

Usage: plot_check.py png FILE WIDTH_IN HEIGHT_IN DPI
       plot_check.py svg FILE
       plot_check.py pdf FILE

png: the signature, the IHDR width × height equal to round(size × dpi) (plot.py never
crops to a tight bounding box), and pixels that are not all one colour (something was
drawn).  svg/pdf: the file starts as its format does and is not trivially small.
Prints one PASS/FAIL line; exit 0 on PASS, 1 on FAIL.  check_png/check_vector are also
imported by plot_batch.py: they return the PASS message or raise CheckFailed.
"""
import struct
import sys


class CheckFailed(Exception):
    pass


def fail(msg):
    raise CheckFailed(msg)


def check_png(path, w_in, h_in, dpi):
    try:
        with open(path, "rb") as f:
            head = f.read(33)
    except OSError as e:
        fail("%s: %s" % (path, e.strerror))
    if len(head) < 33 or head[:8] != b"\x89PNG\r\n\x1a\n":
        fail("%s: not a PNG file" % path)
    length, ctype = struct.unpack(">I4s", head[8:16])
    if ctype != b"IHDR" or length != 13:
        fail("%s: first chunk is %r, not IHDR" % (path, ctype))
    width, height = struct.unpack(">II", head[16:24])
    want = (int(round(w_in * dpi)), int(round(h_in * dpi)))
    if (width, height) != want:
        fail("%s: %d × %d pixels, expected %d × %d (%g × %g in at %g dpi)"
             % (path, width, height, want[0], want[1], w_in, h_in, dpi))
    import numpy as np
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    img = mpimg.imread(path)
    if img.shape[0] != height or img.shape[1] != width:
        fail("%s: decoded shape %s differs from the header" % (path, img.shape))
    rgb = img[..., :3].reshape(-1, 3)
    # Blank = one colour everywhere; a drawn figure has axes, text and data in other colours.
    n_colours = len(np.unique((rgb * 255).astype(np.uint8), axis=0))
    if n_colours < 3:
        fail("%s: only %d colour(s): nothing drawn" % (path, n_colours))
    return "%s is a %d × %d PNG with %d colours" % (path, width, height, n_colours)


def check_vector(kind, path):
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        fail("%s: %s" % (path, e.strerror))
    if kind == "pdf" and not data.startswith(b"%PDF-"):
        fail("%s: not a PDF file" % path)
    if kind == "svg" and (b"<svg" not in data[:2000]):
        fail("%s: not an SVG file" % path)
    if len(data) < 2000:
        fail("%s: only %d bytes" % (path, len(data)))
    return "%s is a %s of %d bytes" % (path, kind.upper(), len(data))


if __name__ == "__main__":
    a = sys.argv[1:]
    try:
        if len(a) == 5 and a[0] == "png":
            print("PASS: " + check_png(a[1], float(a[2]), float(a[3]), float(a[4])))
        elif len(a) == 2 and a[0] in ("svg", "pdf"):
            print("PASS: " + check_vector(a[0], a[1]))
        else:
            print(__doc__)
            sys.exit(2)
    except CheckFailed as e:
        print("FAIL: %s" % e)
        sys.exit(1)
