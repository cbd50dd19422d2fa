#!/usr/bin/env python3
"""The model of docs/scaling.md: time stepping of a lattice split over nodes, from the
costs measured on one machine (lbl-mpi-scaling) and the assumptions given as options.

  python3 benchmarks/mpi_model.py                      # the tables of docs/scaling.md
  python3 benchmarks/mpi_model.py --node-mlups 1200 --link-gbs 25

Per step and node: t = sites / P + (halo bytes / link bandwidth + messages * latency)
+ 2 * halo bytes / memory bandwidth (packing), with no overlap of the exchange and the
step. The blocks are chosen as lbl::choose_dims chooses them (least cut area)."""
import argparse

BYTES_PER_SITE = {"d3q19": 19 * 4 + 4, "d3q27": 27 * 4 + 4}  # float populations in place (lbl-cloud), a density
CROSSING = {"d3q19": 5, "d3q27": 9}  # directions that cross a face


def choose_dims(ranks, e):
    best, best_halo = None, float("inf")
    area = (e[1] * e[2], e[0] * e[2], e[0] * e[1])
    for dz in range(1, ranks + 1):
        for dy in range(1, ranks // dz + 1):
            if ranks % (dz * dy):
                continue
            d = (ranks // (dz * dy), dy, dz)
            if any(d[a] > e[a] for a in range(3)):
                continue
            halo = sum((d[a] - 1) * area[a] for a in range(3))
            if halo < best_halo or (halo == best_halo and (d[2], d[1]) > (best[2], best[1])):
                best, best_halo = d, halo
    return best


def model(name, e, steps, nodes, a):
    sites = e[0] * e[1] * e[2]
    print(f"\n{name}: {e[0]} x {e[1]} x {e[2]} = {sites / 1e9:.2f} G sites, {a.lattice}, {steps} steps")
    print("| nodes | blocks | block | memory per node | step compute | step exchange | exchange share | lighting |")
    print("|---:|---|---|---:|---:|---:|---:|---:|")
    for n in nodes:
        d = choose_dims(n, e)
        block = [-(-e[k] // d[k]) for k in range(3)]  # the largest block
        local = [block[k] + (2 if d[k] > 1 else 0) for k in range(3)]
        memory = local[0] * local[1] * local[2] * BYTES_PER_SITE[a.lattice]
        compute = block[0] * block[1] * block[2] / (a.node_mlups * 1e6)
        halo, messages = 0.0, 0
        for k in range(3):
            if d[k] > 1:
                plane = local[0] * local[1] * local[2] / local[k]
                sides = 2 if d[k] > 2 else 1  # an inner block has two neighbours along the axis
                halo += sides * plane * CROSSING[a.lattice] * 4
                messages += 2 * sides
        exchange = halo / (a.link_gbs * 1e9) + messages * a.latency_us * 1e-6 + 2 * halo / (a.memory_gbs * 1e9)
        total = steps * (compute + exchange)
        print(f"| {n} | {d[0]} x {d[1]} x {d[2]} | {block[0]} x {block[1]} x {block[2]} | {memory / 1e9:.0f} GB "
              f"| {compute:.3f} s | {exchange * 1e3:.1f} ms | {exchange / (compute + exchange):.3f} "
              f"| {total / 60:.1f} min |")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--lattice", default="d3q19", choices=BYTES_PER_SITE)
    p.add_argument("--node-mlups", type=float, default=2500.0,
                   help="a node's step rate, million site updates per second (assumed: 25x the 103 measured on 2 cores)")
    p.add_argument("--memory-gbs", type=float, default=400.0, help="a node's memory bandwidth, GB/s")
    p.add_argument("--link-gbs", type=float, default=12.5, help="a node's network bandwidth, GB/s (100 Gb/s)")
    p.add_argument("--latency-us", type=float, default=2.0, help="per message, microseconds")
    a = p.parse_args()
    nodes = [8, 16, 32, 64]
    # Time stepping to the steady state: about 3 steps per site along the longest edge (measured:
    # 520 + 256 at 256^3, 230 + 128 at 128^3, the default cloud).
    model("1024^3 cloud", (1024, 1024, 1024), 3 * 1024, nodes, a)
    model("Disney cloud, full resolution", (2000, 1350, 2450), 3 * 2450, nodes, a)
    model("Disney cloud, half resolution", (1000, 680, 1230), 3 * 1230, nodes, a)


if __name__ == "__main__":
    main()
