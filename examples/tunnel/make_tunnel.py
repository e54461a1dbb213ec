#!/usr/bin/env python3
"""Writes truth.map and prior.map of examples/tunnel (made for dsp; see README.md).

A U-shaped cave tunnel in rock, 60 x 40 cells (Moving AI text format, '.' free, '@' occupied,
'?' unknown). The tunnel is every cell whose centre lies within a varying radius (3.0 to 3.9
cells) of a hand-placed centre line. truth.map: tunnel free, all rock occupied. prior.map: tunnel
free, its walls (rock cells 8-adjacent to the tunnel) occupied except for holes (unknown), all rock
behind the walls unknown. Deterministic: running it again rewrites the same files.
"""
import math
import os

W, H = 60, 40
# Centre line (x = column, y = row from the top), start end first.
LINE = [(10, 4), (9, 11), (11, 18), (9, 25), (13, 31), (21, 33), (30, 31), (39, 34), (47, 31),
        (51, 25), (49, 18), (51, 11), (50, 4)]
# Holes in the walls: wall cells within 1.5 cells of these points are unknown in the prior.
# The first two face each other across the rock between the legs, out of an 8-cell sensor's reach
# from the ends (the shortcut an unknown-as-free planner takes); the others are scattered along
# the tunnel.
HOLES = [(15, 14), (45, 14), (30, 27), (14, 22), (5, 17), (55, 22), (30, 37)]


def radius(t):
    """Tunnel radius at arc length t along the centre line."""
    return 3.45 + 0.45 * math.sin(0.37 * t) * math.cos(0.11 * t + 1.0)


def distance_to_line(px, py):
    """(distance, arc length at the nearest point) from (px, py) to the centre line."""
    best = (float("inf"), 0.0)
    s = 0.0
    for (ax, ay), (bx, by) in zip(LINE, LINE[1:]):
        dx, dy = bx - ax, by - ay
        seg = math.hypot(dx, dy)
        u = max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / (seg * seg)))
        d = math.hypot(px - (ax + u * dx), py - (ay + u * dy))
        if d < best[0]:
            best = (d, s + u * seg)
        s += seg
    return best


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    tunnel = [[False] * W for _ in range(H)]
    for y in range(1, H - 1):
        for x in range(1, W - 1):
            d, t = distance_to_line(x, y)
            tunnel[y][x] = d <= radius(t)
    wall = [[False] * W for _ in range(H)]
    for y in range(H):
        for x in range(W):
            if tunnel[y][x]:
                continue
            wall[y][x] = any(
                0 <= y + dy < H and 0 <= x + dx < W and tunnel[y + dy][x + dx]
                for dy in (-1, 0, 1) for dx in (-1, 0, 1))
    hole = [[wall[y][x] and any(math.hypot(x - hx, y - hy) <= 1.5 for hx, hy in HOLES)
             for x in range(W)] for y in range(H)]

    def write(name, cell):
        with open(os.path.join(here, name), "w", newline="\n") as f:
            f.write(f"type octile\nheight {H}\nwidth {W}\nmap\n")
            for y in range(H):
                f.write("".join(cell(x, y) for x in range(W)) + "\n")

    write("truth.map", lambda x, y: "." if tunnel[y][x] else "@")
    write("prior.map", lambda x, y: "." if tunnel[y][x] else
          ("?" if hole[y][x] else "@") if wall[y][x] else "?")


if __name__ == "__main__":
    main()
