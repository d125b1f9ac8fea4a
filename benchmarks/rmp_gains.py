"""Controller gains vs walking (docs/rmp.md): steps out of 40 on the LWR and least-squares
primitives of demonstration seeds 0-2.

    python benchmarks/rmp_gains.py
"""

from gaitbo import rmp

for kp, kd in ((400.0, 40.0), (1600.0, 80.0), (2500.0, 100.0)):
    steps = []
    for seed in range(3):
        d = rmp.demonstration(seed)
        for method in ("lwr", "least_squares"):
            wk = rmp.walk(d, rmp.fit_demo(d, method=method), max_steps=40, kp=kp, kd=kd)
            steps.append(wk["steps"])
    print(f"kp={kp:g} kd={kd:g}: steps (seed 0 LWR, LS, seed 1 LWR, LS, seed 2 LWR, LS) = {steps}")
