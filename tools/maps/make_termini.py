#!/usr/bin/env python3
"""Writes maps/termini/termini.pgm and termini.yaml: the default railsan station.

A plausible reconstruction (not a survey) of the 100 m x 172 m region in front of the rails at
Roma Termini, at 1 m per cell. Rows run from the platform heads (top, row 0) to the shopping
gallery (bottom). See maps/termini/README.md for what each obstacle stands for.

Pure standard library, so it runs on a fresh machine: python3 tools/maps/make_termini.py
"""
from collections import deque
from pathlib import Path

ROWS, COLS = 100, 172
FREE, OCCUPIED = 254, 0  # ROS map_saver values

grid = [[FREE] * COLS for _ in range(ROWS)]


def block(r0, c0, r1, c1):
    """Marks rows r0..r1-1, cols c0..c1-1 as occupied."""
    for r in range(max(r0, 0), min(r1, ROWS)):
        for c in range(max(c0, 0), min(c1, COLS)):
            grid[r][c] = OCCUPIED


def clear(r0, c0, r1, c1):
    """Marks rows r0..r1-1, cols c0..c1-1 as free."""
    for r in range(max(r0, 0), min(r1, ROWS)):
        for c in range(max(c0, 0), min(c1, COLS)):
            grid[r][c] = FREE


# Outer walls.
block(0, 0, 1, COLS)
block(ROWS - 1, 0, ROWS, COLS)
block(0, 0, ROWS, 1)
block(0, COLS - 1, ROWS, COLS)

# Platform heads (rows 1-7): the ends of the platforms, separated by the tracks' buffer stops,
# reached through gates in the barrier line at row 8.
for c in range(8, COLS - 4, 8):
    block(1, c, 8, c + 2)          # track ends between two platforms
block(8, 1, 9, COLS - 1)           # barrier line...
for c in range(3, COLS - 4, 8):
    clear(8, c + 1, 9, c + 5)      # ...with a 4 m gate in front of every platform

# Concourse pillars: 2 m x 2 m columns on a 14 m grid.
for r in (18, 32, 46):
    for c in range(12, COLS - 8, 14):
        block(r, c, r + 2, c + 2)

# Departures board and information point island in the middle of the concourse.
block(24, 78, 28, 94)

# Stairs and escalators down to the metro: two wells.
block(52, 28, 58, 44)
block(52, 128, 58, 144)

# Ticket offices along the left wall, service rooms and toilets along the right wall.
block(38, 1, 62, 9)
block(38, 163, 62, COLS - 1)

# Shopping gallery: two rows of shop blocks with 6 m aisles and a 10 m main passage between rows;
# a wide corridor in the middle leads to the main hall (bottom centre).
for r0, r1 in ((64, 74), (84, 96)):
    for c0 in range(6, COLS - 6, 22):
        if 72 <= c0 <= 94:
            continue  # main corridor to the hall
        block(r0, c0, r1, c0 + 16)

# Kiosks in the main passage.
for c in (30, 140):
    block(77, c, 81, c + 4)

# Every free cell must be reachable from every other (8-connected, as the robots move).
free = [(r, c) for r in range(ROWS) for c in range(COLS) if grid[r][c] == FREE]
seen = {free[0]}
queue = deque([free[0]])
while queue:
    r, c = queue.popleft()
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            n = (r + dr, c + dc)
            if 0 <= n[0] < ROWS and 0 <= n[1] < COLS and grid[n[0]][n[1]] == FREE and n not in seen:
                seen.add(n)
                queue.append(n)
assert len(seen) == len(free), f"{len(free) - len(seen)} free cells are unreachable"

out = Path(__file__).resolve().parents[2] / "maps" / "termini"
out.mkdir(parents=True, exist_ok=True)
with open(out / "termini.pgm", "wb") as f:
    f.write(f"P5\n# railsan default station: Roma Termini, 1 m/cell\n{COLS} {ROWS}\n255\n".encode())
    f.write(bytes(v for row in grid for v in row))
(out / "termini.yaml").write_text(
    "image: termini.pgm\n"
    "resolution: 1.0\n"
    "origin: [0.0, 0.0, 0.0]\n"
    "negate: 0\n"
    "occupied_thresh: 0.65\n"
    "free_thresh: 0.196\n"
    "mode: trinary\n")
print(f"{out}/termini.pgm: {COLS} x {ROWS} cells, {len(free)} free ({100 * len(free) / (ROWS * COLS):.1f}%)")
