#!/usr/bin/env python3
"""Writes damaged copies of a .vdb file, one class of damage at a time, to try
a reader on: bit flips, header and descriptor fields set to 0, -1 or huge,
truncations and extensions, metadata counts and string lengths, transform
values (0, negative, NaN, Inf), the root's tile and child counts, and the
8-byte sizes of the compressed leaf chunks. The same seed gives the same files.

    make_vdb_mutants.py INPUT.vdb OUTPUT_DIR [--seed N] [--flips N]

Knows the layout of files of format version 222 and later with one
float or double grid, as OpenVDB writes them.
"""
import argparse
import os
import random
import struct
import sys


class Layout:
    """Offsets of the fields worth damaging, found by walking the file."""

    def __init__(self, data):
        self.data = data
        self.fields = []  # (name, offset, width)
        self.leaf_chunks = []  # (offset of the int64 size, size)
        self.pos = 0
        self.walk()

    def take(self, width, name=None):
        at = self.pos
        if at + width > len(self.data):
            raise ValueError("file ends inside " + (name or "a field"))
        self.pos += width
        if name:
            self.fields.append((name, at, width))
        return self.data[at:at + width]

    def u32(self, name=None):
        return struct.unpack("<I", self.take(4, name))[0]

    def i64(self, name=None):
        return struct.unpack("<q", self.take(8, name))[0]

    def string(self, name):
        n = self.u32(name + ".length")
        return self.take(n)

    def metadata(self, where):
        count = self.u32(where + ".count")
        for i in range(count):
            entry = "%s[%d]" % (where, i)
            self.string(entry + ".name")
            kind = self.string(entry + ".type")
            size = self.u32(entry + ".value_length")
            if kind == b"__delayedload" and size >= 12:
                end = self.pos + size
                self.u32(entry + ".leaf_count")
                for part in ("mask_chunk", "size_chunk"):
                    n = self.u32(entry + "." + part + "_length")
                    self.take(n)
                self.pos = end
            else:
                self.take(size)

    def walk(self):
        self.take(8, "magic")
        version = self.u32("header.format_version")
        if version < 222:
            raise ValueError("format version %d: only 222 and later are walked" % version)
        self.u32("header.library_major")
        self.u32("header.library_minor")
        self.take(1, "header.has_grid_offsets")
        self.take(36, "header.uuid")
        self.metadata("file_metadata")
        grids = self.u32("grid_count")
        if grids < 1:
            return
        self.string("grid.unique_name")
        kind = self.string("grid.type")
        self.string("grid.instance_parent")
        grid_pos = self.i64("grid.grid_pos")
        block_pos = self.i64("grid.block_pos")
        end_pos = self.i64("grid.end_pos")
        self.pos = grid_pos
        compression = self.u32("grid.compression")
        self.metadata("grid_metadata")
        self.string("transform.map_type")
        transform_values = self.pos
        for i in range(6):
            self.fields.append(("transform.value%d" % i, transform_values + 8 * i, 8))
        value_bytes = 8 if b"double" in kind else 4
        self.value_bytes = value_bytes
        # The tree starts where the topology's section begins, after the transform.
        self.tree_pos = self.find_tree(block_pos)
        if self.tree_pos is not None:
            self.pos = self.tree_pos
            self.u32("tree.buffer_count")
            self.take(value_bytes, "root.background")
            self.u32("root.tile_count")
            self.u32("root.child_count")
        self.walk_leaf_chunks(block_pos, end_pos, compression)

    def find_tree(self, block_pos):
        # Map sizes: 18 doubles for the scale-translate maps, 16 for affine, 15 scale, 3 translation.
        for doubles in (18, 16, 15, 3):
            at = self.pos + 8 * doubles
            if at + 12 + self.value_bytes <= block_pos and struct.unpack_from("<i", self.data, at)[0] == 1:
                return at
        return None

    def walk_leaf_chunks(self, block_pos, end_pos, compression):
        """Leaf buffers, in file order: value mask, metadata byte, optional
        inactive values and selection mask, then the chunk with its int64 size."""
        pos = block_pos
        while pos + 64 + 1 + 8 <= end_pos and len(self.leaf_chunks) < 4096:
            pos += 64
            flag = self.data[pos]
            pos += 1
            if flag in (2, 4):
                pos += self.value_bytes
            elif flag == 5:
                pos += 2 * self.value_bytes
            if flag in (3, 4, 5):
                pos += 64
            if not (compression & 5):  # uncompressed: the values themselves
                return
            size = struct.unpack_from("<q", self.data, pos)[0]
            self.leaf_chunks.append((pos, size))
            pos += 8 + (size if size > 0 else -size)


def put(data, offset, width, value):
    out = bytearray(data)
    out[offset:offset + width] = (value & ((1 << (8 * width)) - 1)).to_bytes(width, "little")
    return bytes(out)


def mutants(data, layout, seed, flips):
    rng = random.Random(seed)
    # Fields set to 0, -1, huge and one off.
    for name, offset, width in layout.fields:
        if name == "magic":
            continue
        old = int.from_bytes(data[offset:offset + width], "little")
        values = {"zero": 0, "minus1": -1, "huge": (1 << (8 * width - 1)) - 1, "plus1": old + 1}
        if name.startswith("transform."):
            nan, inf = 0x7FF8000000000000, 0x7FF0000000000000
            values = {"zero": 0, "nan": nan, "inf": inf, "negated": old ^ (1 << 63)}
        for label, value in values.items():
            yield "field-%s-%s" % (name, label), put(data, offset, width, value)
    # The root's tile count 0 -> 1 (and 2) when it holds children only.
    for name, offset, width in layout.fields:
        if name == "root.tile_count" and int.from_bytes(data[offset:offset + 4], "little") == 0:
            yield "root-tiles-0-to-1", put(data, offset, 4, 1)
            yield "root-tiles-0-to-2", put(data, offset, 4, 2)
    # The 8-byte sizes of compressed leaf chunks.
    picks = layout.leaf_chunks[:3] + rng.sample(layout.leaf_chunks[3:], min(5, max(0, len(layout.leaf_chunks) - 3)))
    for i, (offset, size) in enumerate(picks):
        raw = 512 * layout.value_bytes
        for label, value in (("zero", 0), ("minus1", -1), ("huge", (1 << 62)), ("minus-huge", -(1 << 40)),
                             ("plus1", size + 1), ("minus-raw-plus1", -(raw + 1)), ("minus-raw-times8", -8 * raw),
                             ("doubled", 2 * size), ("halved", size // 2)):
            yield "leaf-chunk%d-%s" % (i, label), put(data, offset, 8, value)
    # Truncations at every field's start and at random places; extensions.
    cuts = sorted({offset for _, offset, _ in layout.fields} | {rng.randrange(1, len(data)) for _ in range(20)})
    for cut in cuts:
        yield "truncated-%d" % cut, data[:cut]
    yield "extended-zeros", data + bytes(4096)
    yield "extended-copy", data + data
    # Single bit flips anywhere.
    for _ in range(flips):
        bit = rng.randrange(8 * len(data))
        out = bytearray(data)
        out[bit // 8] ^= 1 << (bit % 8)
        yield "bitflip-%d" % bit, bytes(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("input")
    parser.add_argument("output_dir")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--flips", type=int, default=60)
    args = parser.parse_args()
    with open(args.input, "rb") as f:
        data = f.read()
    layout = Layout(data)
    os.makedirs(args.output_dir, exist_ok=True)
    count = 0
    for name, mutant in mutants(data, layout, args.seed, args.flips):
        with open(os.path.join(args.output_dir, name + ".vdb"), "wb") as f:
            f.write(mutant)
        count += 1
    print("%d mutants of %s (%d fields, %d leaf chunks) in %s" %
          (count, args.input, len(layout.fields), len(layout.leaf_chunks), args.output_dir))
    return 0


if __name__ == "__main__":
    sys.exit(main())
