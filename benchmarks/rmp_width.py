"""Basis width vs the classical fits (docs/rmp.md): imitation mse of LWR and least squares.

python benchmarks/rmp_width.py
"""

import numpy as np
from gaitbo import rmp

for h in (3.63, 8.0, 12.5, 20.0):
    rows = []
    for seed in range(5):
        d = rmp.demonstration(seed)
        sp = d.spectrum
        e = []
        for c in (0, 1):
            kw = dict(tau=sp["period"], g=sp["baseline"][c], r=sp["amplitude"][c], h=h)
            for m in ("lwr", "least_squares"):
                p = rmp.RhythmicPrimitive.fit(d.noisy[c], d.dt, method=m, **kw)
                q0 = sp["baseline"][c] + sp["cos_coef"][c]
                qd0 = sp["sin_coef"][c] * 2 * np.pi / sp["period"]
                q = p.rollout(d.dt, d.t.size, q0, qd0)[0]
                e.append(np.mean((q - d.noisy[c]) ** 2))
        rows.append(e)
    r = np.mean(rows, 0)
    lwr, ls = 1e4 * (r[0] + r[2]) / 2, 1e4 * (r[1] + r[3]) / 2
    print(f"h={h:5.2f}: mean over seeds 0-4 and both legs: LWR {lwr:.2f}e-4, LS {ls:.2f}e-4 rad^2")
