#!/usr/bin/env python3
"""Draws a Moving AI 2D .map with the risk layer and the paths of `dsp plan --output json`.

usage: render_path.py MAP.map OUT.png [--risk-radius R] PATHS.jsonl [PATHS.jsonl ...]

Occupied cells are dark, free cells white, cells with risk (the `released` formula) shaded
orange by their risk, and each file's paths drawn in its own colour (blue, red, green, ...).
Standard library only (zlib + struct write the PNG).
"""
import json
import struct
import sys
import zlib

COLOURS = [(30, 90, 220), (220, 40, 40), (20, 160, 60), (150, 60, 200)]
SCALE = 12


def read_map(path):
    with open(path) as f:
        lines = [l.rstrip("\r\n") for l in f]
    h = int(lines[1].split()[1])
    w = int(lines[2].split()[1])
    rows = lines[4:4 + h]
    return w, h, [[c in "@OT" for c in row[:w]] for row in rows]


def risk(w, h, occ, r):
    out = [[0.0] * w for _ in range(h)]
    for y in range(h):
        for x in range(w):
            best = None
            for dy in range(-r, r + 1):
                for dx in range(-r, r + 1):
                    xx, yy = x + dx, y + dy
                    if 0 <= xx < w and 0 <= yy < h and occ[yy][xx]:
                        d2 = dx * dx + dy * dy
                        best = d2 if best is None else min(best, d2)
            out[y][x] = 0.0 if best is None else 1.0 / (best + 2)  # relative to C_u
    return out


def write_png(path, w, h, pixels):
    raw = b"".join(b"\x00" + bytes(v for px in row for v in px) for row in pixels)
    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


def main(argv):
    if len(argv) < 4:
        sys.exit(__doc__)
    map_path, out_path, rest = argv[1], argv[2], argv[3:]
    r = 2
    if rest[0] == "--risk-radius":
        r, rest = int(rest[1]), rest[2:]
    w, h, occ = read_map(map_path)
    rk = risk(w, h, occ, r)
    cell = [[(40, 40, 40) if occ[y][x] else
             (255, int(255 - 150 * rk[y][x] * 2), int(255 - 230 * rk[y][x] * 2))
             for x in range(w)] for y in range(h)]
    paths = []
    for i, p in enumerate(rest):
        with open(p) as f:
            for line in f:
                j = json.loads(line)
                if j["status"] == "ok":
                    paths.append((COLOURS[i % len(COLOURS)], j["cells"]))
    img = [[cell[y // SCALE][x // SCALE] for x in range(w * SCALE)] for y in range(h * SCALE)]
    for colour, cells in paths:
        for (x0, y0), (x1, y1) in zip(cells, cells[1:]):
            for t in range(4 * SCALE + 1):
                fx = (x0 + (x1 - x0) * t / (4 * SCALE) + 0.5) * SCALE
                fy = (y0 + (y1 - y0) * t / (4 * SCALE) + 0.5) * SCALE
                for oy in range(-1, 2):
                    for ox in range(-1, 2):
                        px, py = int(fx) + ox, int(fy) + oy
                        if 0 <= px < w * SCALE and 0 <= py < h * SCALE:
                            img[py][px] = colour
    write_png(out_path, w * SCALE, h * SCALE, img)


if __name__ == "__main__":
    main(sys.argv)
