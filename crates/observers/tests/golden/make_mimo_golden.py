#!/usr/bin/env python3
"""Reference data for the several-input several-output tests of dyndiag-observers (tests/mimo.rs).

Produces mimo.json next to this script:
- c2d: continuous systems (A, B, C, D) with several inputs and outputs and feed-through, sampled by
  control.c2d(control.ss(A, B, C, D), h, method="zoh"); the sampled (Ad, Bd, Cd, Dd);
- dlqe: control.dlqe(A, I, C, QN, RN) on discrete systems with several outputs: the a-priori
  covariance P (the solution of P = A P A^T + Q - A P C^T (C P C^T + R)^-1 C P A^T) and the gain
  python-control returns, the predictor's L = A P C^T (C P C^T + R)^-1;
- place: observer pole placement with several outputs, control.place(A^T, C^T, poles)^T (SciPy's
  place_poles, Yang-Tits): the poles and the 2-norm condition number of the closed loop's
  eigenvector matrix it achieves (the gain itself is not unique with several outputs).

Run: pip install control scipy numpy && python3 make_mimo_golden.py
Random systems come from numpy.random.default_rng(20261224) (PCG64).
"""

import json
import platform
from pathlib import Path

import control
import numpy as np
import scipy

HERE = Path(__file__).resolve().parent
rng = np.random.default_rng(20261224)


def stable(n):
    f = rng.normal(size=(n, n))
    f -= (np.max(np.linalg.eigvals(f).real) + rng.uniform(0.2, 2.0)) * np.eye(n)
    return f


def rows(m):
    return np.atleast_2d(np.asarray(m, float)).tolist()


c2d = []
# A DC motor with current and speed sensors, voltage and load-torque inputs, a small feed-through
# of the voltage into the current sensor (R=2, L=0.1, Kb=Kt=0.1, J=0.02, b=0.1).
motor_a = np.array([[-20.0, -1.0], [5.0, -5.0]])
motor_b = np.array([[10.0, 0.0], [0.0, -50.0]])
motor_c = np.eye(2)
motor_d = np.array([[0.01, 0.0], [0.0, 0.0]])
c2d.append(("dc motor 2x2", motor_a, motor_b, motor_c, motor_d, 0.01))
for k, (n, r, q) in enumerate([(3, 2, 2), (4, 2, 3), (5, 3, 2), (2, 3, 1), (6, 2, 2)]):
    a = stable(n)
    c2d.append((f"random {n}x{r}x{q} #{k}", a, rng.normal(size=(n, r)), rng.normal(size=(q, n)),
                rng.normal(size=(q, r)), float(rng.choice([0.01, 0.05, 0.1]))))
c2d_cases = []
for name, a, b, c, d, h in c2d:
    sd = control.c2d(control.ss(a, b, c, d), h, method="zoh")
    c2d_cases.append({"name": name, "a": rows(a), "b": rows(b), "c": rows(c), "d": rows(d), "h": h,
                      "ad": rows(sd.A), "bd": rows(sd.B), "cd": rows(sd.C), "dd": rows(sd.D)})

dlqe_cases = []
for k, (n, q) in enumerate([(2, 2), (3, 2), (4, 3), (5, 2), (6, 3)]):
    a = scipy.linalg.expm(stable(n) * 0.05)
    c = rng.normal(size=(q, n))
    g = rng.normal(size=(n, n))
    qn = g @ g.T * 0.01 + 1e-4 * np.eye(n)
    h = rng.normal(size=(q, q))
    rn = h @ h.T * 0.1 + 0.05 * np.eye(q)
    L, P, _ = control.dlqe(a, np.eye(n), c, qn, rn)
    dlqe_cases.append({"name": f"random n={n} q={q} #{k}", "a": rows(a), "c": rows(c), "q": rows(qn),
                       "r": rows(rn), "p": rows(P), "l": rows(L)})
# The 2x2 motor sampled at 10 ms, both sensors.
am = scipy.linalg.expm(motor_a * 0.01)
L, P, _ = control.dlqe(am, np.eye(2), motor_c, np.diag([1e-4, 4e-4]), np.diag([1e-3, 2.5e-5]))
dlqe_cases.append({"name": "dc motor 2x2", "a": rows(am), "c": rows(motor_c), "q": rows(np.diag([1e-4, 4e-4])),
                   "r": rows(np.diag([1e-3, 2.5e-5])), "p": rows(P), "l": rows(L)})

place_cases = []
for k, (n, q) in enumerate([(2, 2), (3, 2), (4, 2), (4, 3), (5, 2), (6, 3)]):
    a = rng.normal(size=(n, n))
    c = rng.normal(size=(q, n))
    poles = -np.sort(rng.uniform(0.5, 6.0, size=n))
    L = control.place(a.T, c.T, poles).T
    _, v = np.linalg.eig(a - L @ c)
    place_cases.append({"name": f"random n={n} q={q} #{k}", "a": rows(a), "c": rows(c),
                        "poles": [[float(p), 0.0] for p in poles], "cond_scipy": float(np.linalg.cond(v))})
# Complex pairs.
for k, (n, q) in enumerate([(4, 2), (6, 2)]):
    a = rng.normal(size=(n, n))
    c = rng.normal(size=(q, n))
    ps = []
    for i in range(n // 2):
        re, im = -rng.uniform(0.5, 4.0), rng.uniform(0.3, 3.0)
        ps += [complex(re, im), complex(re, -im)]
    L = control.place(a.T, c.T, ps).T
    _, v = np.linalg.eig(a - L @ c)
    place_cases.append({"name": f"complex n={n} q={q} #{k}", "a": rows(a), "c": rows(c),
                        "poles": [[p.real, p.imag] for p in ps], "cond_scipy": float(np.linalg.cond(v))})

provenance = {"python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
              "control": control.__version__, "seed": 20261224}
out = {"provenance": provenance, "c2d": c2d_cases, "dlqe": dlqe_cases, "place": place_cases}
(HERE / "mimo.json").write_text(json.dumps(out, indent=1) + "\n")
print(f"{len(c2d_cases)} c2d, {len(dlqe_cases)} dlqe, {len(place_cases)} place cases")
