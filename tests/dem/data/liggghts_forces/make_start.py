#!/usr/bin/env python3
"""Start state for in.state: 40 grains (r = 3, 4, 5 mm, rho = 2650) in a loose heap on the bed
z = 0 of a 6 x 4 cm box, each within 0.4 mm of its lattice place, moving at up to 0.5 m/s per
component and spinning at up to 50 rad/s per component (seed 7). Written as a LAMMPS data file
for atom_style granular (SI), atom types 1 = grains, 2 = walls."""
import random

random.seed(7)
radii = [0.003, 0.004, 0.005]
grains = []
pitch = 0.0102  # centre spacing of the lattice, > 2 r_max: no overlap at the start
for k in range(3):
    for j in range(3):
        for i in range(5):
            if len(grains) == 40:
                break
            r = radii[(i + 2 * j + k) % 3]
            x = 0.006 + i * pitch + random.uniform(-4e-4, 4e-4)
            y = 0.006 + j * pitch + random.uniform(-4e-4, 4e-4)
            z = 0.0052 + k * pitch + random.uniform(0.0, 4e-4)
            v = [random.uniform(-0.5, 0.5) for _ in range(3)]
            w = [random.uniform(-50.0, 50.0) for _ in range(3)]
            grains.append((r, (x, y, z), v, w))
with open("start.data", "w") as f:
    f.write("hdz LIGGGHTS force fixture: start state (make_start.py)\n\n")
    f.write("%d atoms\n2 atom types\n\n" % len(grains))
    f.write("0 0.06 xlo xhi\n0 0.04 ylo yhi\n0 0.06 zlo zhi\n\nAtoms\n\n")
    for n, (r, x, _, _) in enumerate(grains, 1):
        f.write("%d 1 %.17g 2650 %.17g %.17g %.17g 0 0 0\n" % (n, 2 * r, x[0], x[1], x[2]))
    f.write("\nVelocities\n\n")
    for n, (_, _, v, w) in enumerate(grains, 1):
        f.write("%d %.17g %.17g %.17g %.17g %.17g %.17g\n" % (n, v[0], v[1], v[2], w[0], w[1], w[2]))
