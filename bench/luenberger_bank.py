#!/usr/bin/env python3
"""Reference implementation of one simulated run with a bank of Luenberger observers, in NumPy with
python-control, for dyndiag's speed comparison (`cargo bench -p dyndiag-functional --bench bank`).

It reads examples/auv/gravimeter.toml (the plant's matrices are expressions over its parameters),
discretises the plant and the disturbance input exactly (scipy zero-order hold), places the observer
poles e^{lambda h} with control.place on the dual pair, and runs, sample by sample, the plant, noise, both
observers (nominal and fault), the windowed residual RMS and the smallest-residual decision - the same
per-sample work as dyndiag's Luenberger bank (the disturbance is held over each sample here, a cheaper
approximation than dyndiag's exact harmonic generators). Prints `steps_per_second N`.

Usage: python3 bench/luenberger_bank.py [--runs R]
"""
import math
import sys
import time
import tomllib

import control
import numpy as np
from scipy.signal import cont2discrete


def matrices(doc, params):
    env = dict(params)
    ev = lambda e: float(eval(str(e), {"__builtins__": {}}, env))
    m = doc["model"]
    F = np.array([[ev(x) for x in row] for row in m["F"]])
    G = np.array([[ev(x)] for x in m["G"]])
    H = np.array([[ev(x) for x in m["H"]]])
    E = np.array([[ev(x) for x in row] for row in m["E"]])
    return F, G, H, E


def main():
    runs = int(sys.argv[sys.argv.index("--runs") + 1]) if "--runs" in sys.argv else 5
    doc = tomllib.load(open("examples/auv/gravimeter.toml", "rb"))
    params = dict(doc["parameters"])
    h = doc["simulation"]["sample_time"]
    # dyndiag_plant::Simulation::samples: a quotient within 1e-12 below an integer counts as it.
    samples = int(math.floor(doc["simulation"]["duration"] / h * (1 + 1e-12))) + 1
    poles = doc["observers"]["poles"]
    fault = doc["faults"][0]
    faulty = dict(params)
    for name, dev in fault["deviations"].items():
        faulty[name] = params[name] * (1 + float(dev.strip("%")) / 100)
    hyps = [matrices(doc, params), matrices(doc, faulty)]
    disc = []
    for F, G, H, E in hyps:
        A, BE, _, _, _ = cont2discrete((F, np.hstack([G, E]), H, np.zeros((1, 1 + E.shape[1]))), h, method="zoh")
        mu = [math.exp(p * h) for p in poles]
        L = control.place(A.T, H.T, mu).T
        disc.append((A, BE[:, :1], BE[:, 1:], H, L))
    window = int(round(doc["banks"][0]["decision"]["window"] / h))
    sigma = doc["noise"]["sigma"]
    a_noise = math.exp(-2 * math.pi * doc["noise"]["bandwidth"] * h)
    amp = doc["input"]["amplitude"]
    freq = doc["input"]["frequency"]
    rng = np.random.default_rng(1)
    steps = 0
    t0 = time.perf_counter()
    for _ in range(runs):
        x = np.zeros((4, 1))
        xh = [np.zeros((4, 1)) for _ in disc]
        ring = np.zeros((len(disc), window))
        v = 0.0
        decisions = []
        for k in range(samples):
            t = k * h
            u = amp * math.sin(2 * math.pi * freq * t)
            d = np.array([[0.01 * math.sin(0.8 * t)], [0.005 * math.sin(1.1 * t)]])
            y = (disc[0][3] @ x).item() + v
            for i, (A, B, Ed, H, L) in enumerate(disc):
                r = y - (H @ xh[i]).item()
                ring[i, k % window] = r * r
                xh[i] = A @ xh[i] + B * u + L * r
            if k % 10 == 0:
                decisions.append(int(np.argmin(ring.sum(axis=1))))
            A, B, Ed, H, L = disc[0]
            x = A @ x + B * u + Ed @ d
            v = a_noise * v + sigma * math.sqrt(1 - a_noise * a_noise) * rng.standard_normal()
            steps += 1
    dt = time.perf_counter() - t0
    print(f"steps_per_second {steps / dt:.1f}")
    print(f"versions numpy {np.__version__} control {control.__version__}")


if __name__ == "__main__":
    main()
