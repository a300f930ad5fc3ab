# A small SLAM-style map for the floor-plan examples and tests: two rooms and a corridor
# room, specks of noise, a free streak through the east wall, an unknown patch.
image: lab.pgm
resolution: 0.05
origin: [-2.0, -1.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
