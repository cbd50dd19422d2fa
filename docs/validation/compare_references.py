#!/usr/bin/env python3
"""Two Monte Carlo references of one scene (lbl-equal-time --images A and --images B):
their relative MSE against each other over the cloud's pixels, beside what their
own noise alone would give (the sum of both noises). A difference well above that
sum is a bias of one against the other.
Usage: compare_references.py FOLDER_A FOLDER_B"""
import struct
import sys

SKY, EPS = 0.15, 1e-4


def read_pfm(path):
    """The first channel of a PFM, as a flat list (row order does not matter here)."""
    with open(path, "rb") as f:
        kind = f.readline().strip()
        width, height = map(int, f.readline().split())
        scale = float(f.readline())
        data = f.read()
    channels = 3 if kind == b"PF" else 1
    n = width * height * channels
    values = struct.unpack(("<" if scale < 0 else ">") + f"{n}f", data[: 4 * n])
    return (width, height), values[::channels]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    a, b = sys.argv[1:]
    size_a, ra = read_pfm(f"{a}/reference.pfm")
    size_b, rb = read_pfm(f"{b}/reference.pfm")
    _, sa = read_pfm(f"{a}/reference-standard-error.pfm")
    _, sb = read_pfm(f"{b}/reference-standard-error.pfm")
    if size_a != size_b:
        sys.exit(f"the references' sizes differ: {size_a} and {size_b}")
    diff = na = nb = 0.0
    n = 0
    for x, y, ex, ey in zip(ra, rb, sa, sb):
        if abs(x - SKY) <= 1e-3 * SKY:
            continue
        r = 0.5 * (x + y)
        w = 1 / (r * r + EPS)
        diff += (x - y) ** 2 * w
        na += ex * ex * w
        nb += ey * ey * w
        n += 1
    diff, na, nb = diff / n, na / n, nb / n
    print(f"{n} cloud pixels: relative MSE between them {diff:.3g}; "
          f"noise {na:.3g} + {nb:.3g} = {na + nb:.3g}; ratio {diff / (na + nb):.2f}")


if __name__ == "__main__":
    main()
