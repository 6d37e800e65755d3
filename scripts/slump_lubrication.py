#!/usr/bin/python3
"""The 2-D Bingham slump of the shallow-layer (lubrication) theory, solved in 1-D.

Balmforth, Craster, Rust & Sassi (2006), Matson & Hogg (2007): on a horizontal bed the depth h(x, t)
obeys h_t = d/dx [ rho g / (6 mu) Y^2 (3 h - Y) h_x ], with the yield surface Y = max(0, h - B/|h_x|),
B = tau0 / (rho g), a closed back wall at x = 0; the slump arrests on the critical profile
h = sqrt(2 B (x_f - x)), approached algebraically in time (Matson & Hogg: as 1/t^n). The release is
the one of tests/cfd/test_slump.cpp (H = 0.04 m, L = 0.2 m, S = tau0 L / (rho g H^2) = 0.125);
this prints the front and the wall depth at a few times, to compare with hdz's approach to arrest
(docs/cfd.md, "Slurry-only control"). Explicit finite volumes on N cells over 0.5 m.

    scripts/slump_lubrication.py [MU_P (Pa s, default 2)] [N (default 250)]
"""
import sys

import numpy as np

rho, g = 1600.0, 9.81
mu = float(sys.argv[1]) if len(sys.argv) > 1 else 2.0
N = int(sys.argv[2]) if len(sys.argv) > 2 else 250
H, L, S = 0.04, 0.2, 0.125
B = S * H * H / L
dx = 0.5 / N
x = (np.arange(N) + 0.5) * dx
h = np.where(x < L, H, 0.0)
x_f = (3 * H * L / (2 * np.sqrt(2 * B))) ** (2.0 / 3.0)
print(f"closed form: x_f {x_f:.4f} m, h(0) {np.sqrt(2 * B * x_f):.4f} m (tau0 {B * rho * g:.3f} Pa, mu_p {mu} Pa s)")
t = 0.0
for t_out in [0.5, 1, 2, 3, 4, 6, 6.6, 8, 10, 20, 40]:
    while t < t_out - 1e-12:
        hx = np.diff(h) / dx
        hf = 0.5 * (h[1:] + h[:-1])
        Y = np.maximum(0.0, hf - B / np.maximum(np.abs(hx), 1e-30))
        D = rho * g / (6 * mu) * Y**2 * (3 * hf - Y)
        dt = min(0.2 * dx * dx / max(D.max(), 1e-12), t_out - t)
        q = -D * hx  # flux through the inner faces; none through the walls
        h[1:-1] -= dt * (q[1:] - q[:-1]) / dx
        h[0] -= dt * q[0] / dx
        h[-1] += dt * q[-1] / dx
        t += dt
    front = x[np.nonzero(h > 1e-4)[0].max()] + 0.5 * dx
    print(f"t {t:5.1f} s  front {front:.4f} m ({100 * (front / x_f - 1):+.1f} %)  h(0) {h[0]:.4f} m")
