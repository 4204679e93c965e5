#!/usr/bin/env python3
"""The NumPy peer of a dyndiag Monte Carlo campaign on examples/auv/gravimeter.toml: many runs at once.

Where bench/luenberger_bank.py simulates one run at a time with a per-sample Python loop, this script is
what a capable NumPy user writes for a campaign: every run of the campaign advances together, in arrays
of shape (hypotheses ×) states × runs (the runs on the contiguous axis, see the NumPy section), with one
Python loop over the samples (and, with --numba, the same work compiled by numba as loops over runs and
samples). Per sample and run it does the work of dyndiag's
simulator (crates/functional/src/scenario.rs) and of one bank (crates/functional/src/bank.rs):

- the plant: the exact zero-order-hold step of the true hypothesis (nominal or the file's first fault,
  switched on and off as the fault's `switching` says, with a random offset per run), the plant being
  augmented with the generators of the disturbance harmonics, whose sin/cos states advance by an exact
  rotation per sample (re-anchored on sin/cos of the phase every 1000 samples, as dyndiag does), random
  phases per run; the input held over each sample; AR(1) band-limited Gaussian measurement noise;
- `--bank luenberger`: one predictor-form Luenberger observer per hypothesis (nominal, fault), gains
  placed at e^{λh} with python-control `place` on the dual pair, squared residuals summed over the
  moving window of the bank's decision settings, a smallest-residual decision every `decide_every` after
  the guard;
- `--bank interval`: one interval observer per hypothesis in the diagonalising coordinates z = T x
  (T A − diag(μ) T = M H, rows of unit length, μ = e^{λh}), bounds propagated with the positive and
  negative parts of T⁻¹ and of H T⁻¹, the constant box of the one-step disturbance (amplitude sums) and
  the noise bound V = kσ, with the same rounding and model-accuracy allowances as dyndiag's
  `IntervalObserver`; y tested against each envelope before it is used; an inconsistent observer
  restarts from the hull of all bounds widened by the initial box's half-widths and sits out the guard;
  the unique-consistent decision (undetermined counted as wrong).

Wrong decisions are counted, so none of the work can be skipped.

Usage: python3 bench/numpy_campaign.py --bank luenberger|interval [--runs R] [--numba] [--seed S]
Prints `ms_per_run X` (wall time of the runs / R: set-up — discretisation, design, numba compilation —
excluded), `samples N` (per run), then the wrong decisions and the versions used.
"""
import os

# One thread: the comparison is per core. Must be set before NumPy (and its BLAS) is imported.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import tomllib  # noqa: E402
from pathlib import Path  # noqa: E402

import control  # noqa: E402
import numpy as np  # noqa: E402
from scipy.linalg import expm  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PLANT = ROOT / "examples" / "auv" / "gravimeter.toml"
TAU = 2.0 * math.pi
EPS = float(np.finfo(float).eps)
FUNCS = {
    "sqrt": math.sqrt, "exp": math.exp, "ln": math.log, "log10": math.log10, "sin": math.sin,
    "cos": math.cos, "tan": math.tan, "abs": abs, "pi": math.pi,
}
ANCHOR = 1000  # samples between re-anchorings of the harmonic generators (as dyndiag's simulator)
NOISE_BLOCK = 512  # samples of noise drawn per call of the generator


# ---------------------------------------------------------------------------------------------------
# Set-up: the plant file, exact discretisation, observer design (not timed)
# ---------------------------------------------------------------------------------------------------

def evaluate(expr, params):
    """A number or an expression of the plant format (`^` is the power) over the parameters."""
    if isinstance(expr, (int, float)):
        return float(expr)
    return float(eval(str(expr).replace("^", "**"), {"__builtins__": {}}, {**FUNCS, **params}))


def deviate(value, dev, size=None):
    """A fault's deviation: "+10%" relative (its magnitude replaced by `size` when given, the sign
    kept), "+0.08" absolute, "=1.2" set."""
    dev = dev.strip()
    if dev.startswith("="):
        return float(dev[1:])
    if dev.endswith("%"):
        rel = float(dev[:-1]) / 100.0
        if size is not None:
            rel = math.copysign(size, rel)
        return value * (1.0 + rel)
    return value + float(dev)


def matrices(doc, params):
    m = doc["model"]
    F = np.array([[evaluate(x, params) for x in row] for row in m["F"]])
    G = np.array([evaluate(x, params) for x in m["G"]])
    H = np.array([evaluate(x, params) for x in m["H"]])
    E = np.array([[evaluate(x, params) for x in row] for row in m["E"]]).reshape(len(F), -1)
    return F, G, H, E


def interval(spec):
    """(lo, hi) of a number or an interval [lo, hi]."""
    return (float(spec[0]), float(spec[1])) if isinstance(spec, list) else (float(spec), float(spec))


class Setup:
    """Everything that does not depend on the runs: the file read, the plant's exact steppers, the
    banks' designs."""

    def __init__(self, path=PLANT, fault_size=None, disturbance_scale=1.0):
        doc = tomllib.load(open(path, "rb"))
        self.doc = doc
        params = {k: float(v) for k, v in doc.get("parameters", {}).items()}
        self.h = h = float(doc["simulation"]["sample_time"])
        # dyndiag_plant::Simulation::samples: a quotient within 1e-12 below an integer counts as it.
        self.samples = int(math.floor(float(doc["simulation"]["duration"]) / h * (1 + 1e-12))) + 1
        # Hypotheses: nominal, then every fault as written.
        self.faults = doc.get("faults", [])
        self.hyps = [matrices(doc, params)]
        for f in self.faults:
            p = dict(params)
            for name, dev in f["deviations"].items():
                p[name] = deviate(params[name], dev, fault_size)
            self.hyps.append(matrices(doc, p))
        self.n = n = self.hyps[0][0].shape[0]
        self.hrow = self.hyps[0][2]
        # Harmonics, channel by channel: (channel, amplitude interval, angular frequency, phase interval).
        self.harm = []
        self.bound = []
        for j, d in enumerate(doc.get("disturbances", [])):
            total = 0.0
            for hm in d["harmonics"]:
                alo, ahi = (disturbance_scale * a for a in interval(hm["amplitude"]))
                freq = float(hm["frequency"]) if "frequency" in hm else 1.0 / float(hm["period"])
                plo, phi = interval(hm["phase"]) if "phase" in hm else (0.0, TAU)
                self.harm.append((j, alo, ahi, TAU * freq, plo, phi))
                total += ahi
            self.bound.append(total)
        self.bound = np.array(self.bound)
        nh = len(self.harm)
        self.nh = nh
        self.omega = np.array([x[3] for x in self.harm])
        # The input, the same in every run.
        inp = doc["input"]
        t = np.arange(self.samples) * h
        kind = inp["kind"]
        if kind == "constant":
            self.u = np.full(self.samples, float(inp["value"]))
        elif kind in ("sine", "square"):
            arg = TAU * float(inp["frequency"]) * t + float(inp.get("phase", 0.0))
            shape = np.sin(arg) if kind == "sine" else np.where(np.mod(arg, TAU) < math.pi, 1.0, -1.0)
            self.u = float(inp.get("offset", 0.0)) + float(inp["amplitude"]) * shape
        else:  # step
            self.u = float(inp.get("offset", 0.0)) + np.where(
                t >= float(inp.get("start", 0.0)), float(inp["amplitude"]), 0.0)
        # Noise.
        noise = doc["noise"]
        self.sigma = float(noise["sigma"])
        self.a_noise = math.exp(-TAU * float(noise["bandwidth"]) * h)
        self.drive = self.sigma * math.sqrt(1.0 - self.a_noise ** 2)
        self.V = float(noise["k"]) * self.sigma
        self.x_lo = np.array(doc["initial"]["lo"], dtype=float)
        self.x_hi = np.array(doc["initial"]["hi"], dtype=float)
        # The fault's switching (the campaign runs one fault at a time: the first).
        sw = self.faults[0]["switching"] if self.faults else {"kind": "abrupt", "at": 1e300}
        self.switching = sw
        # The exact steppers: exp of the plant augmented with the harmonic generators and the held input.
        dim = n + 2 * nh + 1
        self.phi = []
        for F, G, H, E in self.hyps:
            M = np.zeros((dim, dim))
            M[:n, :n] = F
            for k, (j, _, _, w, _, _) in enumerate(self.harm):
                s = n + 2 * k
                M[:n, s] = E[:, j]
                M[s, s + 1] = w
                M[s + 1, s] = -w
            M[:n, -1] = G
            self.phi.append(expm(M * h))
        self.rot = self.phi[0][n:n + 2 * nh, n:n + 2 * nh]  # the generators' exact rotation
        self.banks = {b["kind"]: b for b in doc.get("banks", [])}
        self.poles = doc.get("observers", {}).get("poles")

    def decision(self, kind):
        b = self.banks[kind]
        d = b["decision"]
        h = self.h
        guard = min(int(round(float(d["guard"]) / h)), self.samples)
        every = max(int(round(float(d["decide_every"]) / h)), 1)
        return b, d, guard, every

    def bank_poles(self, kind):
        return [float(p) for p in self.banks[kind].get("poles", self.poles)]

    def discretise(self, F, G, E):
        """Exact ZOH (A, B, ∫e^{Fs}ds E) and dyndiag's guaranteed bound of ∫|e^{Fs} E| ds (Metzler
        majorant, 16 subintervals)."""
        n, p, h = F.shape[0], E.shape[1], self.h
        aug = np.zeros((n + 1 + p, n + 1 + p))
        aug[:n, :n] = F
        aug[:n, n] = G
        aug[:n, n + 1:] = E
        big = expm(aug * h)
        A, B, e_int = big[:n, :n], big[:n, n], big[:n, n + 1:]
        maj = np.abs(F)
        np.fill_diagonal(maj, np.diag(F))
        nsub = 16
        tau = h / nsub
        aug2 = np.zeros((n + p, n + p))
        aug2[:n, :n] = maj
        aug2[:n, n:] = np.abs(E)
        phi = expm(aug2 * tau)[:n, n:]
        e_abs = phi.copy()
        step = expm(F * tau)
        power = step.copy()
        for k in range(1, nsub):
            e_abs += np.abs(power) @ phi
            power = power @ step
        gamma = 64.0 * (n + p + nsub) * EPS
        e_abs = np.maximum(e_abs * (1 + gamma) + gamma * e_abs.max(), np.abs(e_int))
        return A, B, e_int, e_abs

    def luenberger_design(self):
        """Per hypothesis (A, B, L) with eig(A − L H) = e^{λh} (control.place on the dual pair)."""
        mu = [math.exp(p * self.h) for p in self.bank_poles("luenberger")]
        out = []
        for F, G, H, E in self.hyps:
            A, B, _, _ = self.discretise(F, G, E)
            L = control.place(A.T, H.reshape(-1, 1), mu).T.ravel()
            out.append((A, B, L))
        return out

    def interval_design(self):
        """Per hypothesis the constants of dyndiag's IntervalObserver (crates/observers/src/interval.rs)."""
        n, h, V = self.n, self.h, self.V
        mu = np.array([math.exp(p * h) for p in self.bank_poles("interval")])
        delta = 1e-14
        gamma = 4.0 * (n + 4) * EPS
        out = []
        for F, G, H, E in self.hyps:
            A, B, e_int, e_abs = self.discretise(F, G, E)
            # The one-step disturbance box for |d_j| <= amplitude sum (mid = 0).
            rad = self.bound * (1 + 2 * EPS)
            w_hi = e_abs @ rad
            w_lo = -w_hi
            T = np.zeros((n, n))
            m = np.zeros(n)
            for i, mui in enumerate(mu):
                x = np.linalg.solve(A.T - mui * np.eye(n), H)
                nx = np.linalg.norm(x)
                T[i] = x / nx
                m[i] = 1.0 / nx
            Ti = np.linalg.inv(T)
            Tp, Tn, Ta = np.maximum(T, 0), np.maximum(-T, 0), np.abs(T)
            Tip, Tin, Tia = np.maximum(Ti, 0), np.maximum(-Ti, 0), np.abs(Ti)
            ma = np.abs(m)
            rowsum = Ta.sum(axis=1)
            k_hi = Tp @ w_hi - Tn @ w_lo + ma * V
            k_lo = Tp @ w_lo - Tn @ w_hi - ma * V
            k_abs = Ta @ np.maximum(np.abs(w_lo), np.abs(w_hi)) + ma * V
            Lam = np.diag(mu)
            resid = T @ A - Lam @ T - np.outer(m, H)
            r_abs = np.abs(resid) + (Ta @ np.abs(A) + np.abs(Lam) @ Ta + np.outer(ma, np.abs(H))) * (2 * gamma)
            Em = np.eye(n) - Ti @ T
            e_m = np.abs(Em) + Tia @ Ta * (2 * gamma)
            e_rowsum = e_m.sum(axis=1)
            e_norm = e_rowsum.max()
            h_e = np.abs(H) @ e_rowsum
            c = H @ Ti
            dw = w_hi - w_lo
            zss = (Ta @ dw + ma * 2 * V) / (1 - mu)
            out.append(dict(
                mu=mu, T=T, Ti=Ti, Tp=Tp, Tn=Tn, Ta=Ta, Tip=Tip, Tin=Tin, Tia=Tia, m=m, ma=ma,
                tb=T @ B, tb_abs=Ta @ np.abs(B), c_pos=np.maximum(c, 0), c_neg=np.maximum(-c, 0),
                c_mag=np.abs(H) @ Tia, k_hi=k_hi, k_lo=k_lo, k_abs=k_abs, r_abs=r_abs, rowsum=rowsum,
                model_a=delta * np.abs(A).max(), model_b=delta * np.abs(B).max(), e_rowsum=e_rowsum,
                e_norm=e_norm, h_e=h_e, gamma=gamma, L=Ti @ m, width_y=np.abs(c) @ zss + 2 * V,
                cond=np.linalg.cond(T)))
        return out

    # Per-run draws, vectorised: amplitudes and phases, switching offsets, initial states, noise start.
    def draw(self, rng, runs):
        harm = self.harm
        alo = np.array([x[1] for x in harm])
        ahi = np.array([x[2] for x in harm])
        plo = np.array([x[4] for x in harm])
        phi = np.array([x[5] for x in harm])
        amp = alo + (ahi - alo) * rng.random((runs, self.nh))
        phase = plo + (phi - plo) * rng.random((runs, self.nh))
        sw = self.switching
        if sw["kind"] == "periodic":
            period = float(sw["period"])
            off = sw["offset"]
            offset = period * rng.random(runs) if off == "random" else np.full(runs, float(off))
        else:
            at = sw["at"]
            dur = float(self.doc["simulation"]["duration"])
            offset = dur * rng.random(runs) if at == "random" else np.full(runs, float(at))
        x0 = self.x_lo + (self.x_hi - self.x_lo) * rng.random((runs, self.n))
        v0 = self.sigma * rng.standard_normal(runs)
        return amp, phase, offset, x0, v0

    def switching_code(self):
        """(periodic?, period, on-time) for the compiled loops."""
        sw = self.switching
        if sw["kind"] == "periodic":
            return 1, float(sw["period"]), float(sw["duty"]) * float(sw["period"])
        return 0, 0.0, 0.0


# ---------------------------------------------------------------------------------------------------
# NumPy: all runs at once, one Python loop over the samples
#
# Layout: the runs are the last, contiguous axis — states × runs (hypotheses × states × runs for the
# banks) — and products are A @ X with X of shape n × runs. With runs × states, every operation that
# broadcasts a per-state constant or a per-run value runs NumPy's inner loop over the n = 4 states
# only: at R = 5000 the runs × states version took 1.3× (Luenberger) and 2.3× (interval) as long
# (bench/README.md).
# ---------------------------------------------------------------------------------------------------

class Plant:
    """The true plant of every run: S = [x; generator states; u], (n + 2·harmonics + 1) × runs."""

    def __init__(self, su, rng, runs):
        n, nh = su.n, su.nh
        self.su, self.rng, self.runs, self.n, self.nh = su, rng, runs, n, nh
        amp, phase, self.offset, x0, self.v = su.draw(rng, runs)
        self.amp, self.phase = np.ascontiguousarray(amp.T), np.ascontiguousarray(phase.T)
        dim = n + 2 * nh + 1
        self.S = np.zeros((dim, runs))
        self.S[:n] = x0.T
        # One product per sample gives the nominal next x and what the fault adds to it:
        # O = W @ S = [Φ0 s; (Φ1 − Φ0) s], x' = Φ0 s + active·(Φ1 − Φ0) s (the rows of x in Φ).
        phi0 = su.phi[0][:n, :]
        phi1 = su.phi[1 if len(su.phi) > 1 else 0][:n, :]
        self.W = np.concatenate([phi0, phi1 - phi0])
        self.O = np.empty((2 * n, runs))
        # The generators rotate in place: (sin, cos)' = (sin c + cos s, cos c − sin s).
        self.cr = np.array([su.rot[2 * j, 2 * j] for j in range(nh)])[:, None]
        self.sr = np.array([su.rot[2 * j, 2 * j + 1] for j in range(nh)])[:, None]
        self.t1 = np.empty((nh, runs))
        self.t2 = np.empty((nh, runs))
        self.y = np.empty(runs)
        self.ph = np.empty(runs)
        self.fl = np.empty(runs)
        self.active = np.zeros(runs, dtype=bool)
        self.activef = np.zeros(runs)
        self.truth = np.zeros(runs, dtype=np.intp)
        self.arg = np.empty((nh, runs))
        self.noise = np.empty((NOISE_BLOCK, runs))
        sw = su.switching
        self.periodic = sw["kind"] == "periodic"
        if self.periodic:
            self.inv_period = 1.0 / float(sw["period"])
            self.duty = float(sw["duty"])

    def measure(self, k):
        """Truth (hypothesis index) and y at sample k."""
        t = k * self.su.h
        if self.periodic:
            # In force when frac((t − offset) / period) < duty (np.mod is 9× slower than floor).
            ph, fl = self.ph, self.fl
            np.subtract(t, self.offset, out=ph)
            ph *= self.inv_period
            np.floor(ph, out=fl)
            ph -= fl
            np.less(ph, self.duty, out=self.active)
        else:
            np.less_equal(self.offset, t, out=self.active)
        self.truth[:] = self.active
        self.activef[:] = self.active
        np.matmul(self.su.hrow, self.S[:self.n], out=self.y)
        self.y += self.v
        return self.truth, self.y

    def advance(self, k):
        n, nh, S, O = self.n, self.nh, self.S, self.O
        if k % ANCHOR == 0:
            np.multiply(self.su.omega[:, None], k * self.su.h, out=self.arg)
            self.arg += self.phase
            S[n:n + 2 * nh:2] = self.amp * np.sin(self.arg)
            S[n + 1:n + 2 * nh:2] = self.amp * np.cos(self.arg)
        S[-1] = self.su.u[k]
        np.matmul(self.W, S, out=O)
        O[n:] *= self.activef
        np.add(O[:n], O[n:], out=S[:n])
        sn, cs, t1, t2 = S[n:n + 2 * nh:2], S[n + 1:n + 2 * nh:2], self.t1, self.t2
        np.multiply(sn, self.sr, out=t1)
        np.multiply(cs, self.sr, out=t2)
        sn *= self.cr
        sn += t2
        cs *= self.cr
        cs -= t1
        j = k % NOISE_BLOCK
        if j == 0:
            self.rng.standard_normal(out=self.noise)
            self.noise *= self.su.drive
        self.v *= self.su.a_noise
        self.v += self.noise[j]


def numpy_luenberger(su, runs, seed):
    rng = np.random.default_rng(seed)
    design = su.luenberger_design()
    _, dec, guard, every = su.decision("luenberger")
    window = max(int(round(float(dec["window"]) / su.h)), 1)
    nhyp, n = len(design), su.n
    # One product per sample and hypothesis gives the residual and the predictor step together:
    # [x̂' − B u; r] = M @ [x̂; y],  M = [[A − L H, L], [−H, 1]]  (x̂' = A x̂ + B u + L r, r = y − H x̂).
    M = np.zeros((nhyp, n + 1, n + 1))
    for i, (A, B, L) in enumerate(design):
        M[i, :n, :n] = A - np.outer(L, su.hrow)
        M[i, :n, n] = L
        M[i, n, :n] = -su.hrow
        M[i, n, n] = 1.0
    Bs = np.stack([B for _, B, _ in design])[:, :, None]   # (H, n, 1)
    centre = 0.5 * (su.x_lo + su.x_hi)
    t0 = time.perf_counter(), time.process_time()
    plant = Plant(su, rng, runs)
    X = np.empty((nhyp, n + 1, runs))   # [x̂; y]
    X[:, :n] = centre[:, None]
    Xn = np.empty_like(X)
    uB = np.empty((nhyp, n, 1))
    ring = np.zeros((window, nhyp, runs))
    acc = np.zeros((nhyp, runs))
    decided = np.empty(runs, dtype=np.intp)
    wrong = total = 0
    for k in range(su.samples):
        truth, y = plant.measure(k)
        X[:, n] = y
        np.matmul(M, X, out=Xn)
        r = Xn[:, n]
        slot = ring[k % window]
        acc -= slot
        np.multiply(r, r, out=slot)
        acc += slot
        np.multiply(Bs, su.u[k], out=uB)
        Xn[:, :n] += uB
        X, Xn = Xn, X
        if k >= guard and (k - guard) % every == 0:
            # Smallest windowed RMS = smallest windowed sum of squares (same window length for all).
            np.argmin(acc, axis=0, out=decided)
            wrong += int(np.count_nonzero(decided != truth))
            total += runs
        plant.advance(k)
    return (time.perf_counter() - t0[0], time.process_time() - t0[1]), wrong, total


def numpy_interval(su, runs, seed):
    rng = np.random.default_rng(seed)
    design = su.interval_design()
    _, dec, guard, every = su.decision("interval")
    reinit = dec.get("reinit", "on-inconsistency")
    if reinit not in ("on-inconsistency", "never"):
        sys.exit(f"reinit = {reinit!r} is not implemented here")
    glen = int(round(float(dec.get("reinit_guard", dec["guard"])) / su.h))
    undetermined_wrong = dec.get("undetermined", "error") == "error"
    nhyp, n, V = len(design), su.n, su.V
    col = lambda key: np.stack([d[key] for d in design])[:, :, None]  # (H, n, 1)  # noqa: E731
    per = lambda key: np.array([d[key] for d in design])[:, None]      # (H, 1)     # noqa: E731
    gamma = design[0]["gamma"]
    # Interval arithmetic as block matrices on stacked [lo; hi]:
    # [x_lo; x_hi; cz_lo; cz_hi] = XC @ [z_lo; z_hi],  XC = [[Ti⁺, −Ti⁻], [−Ti⁻, Ti⁺], [c⁺, −c⁻], [−c⁻, c⁺]].
    XC = np.zeros((nhyp, 2 * n + 2, 2 * n))
    TB = np.zeros((nhyp, 2 * n, 2 * n))   # [z_lo; z_hi] = TB @ [x_lo; x_hi] (the positive/negative parts of T)
    Q1 = np.zeros((nhyp, n + 1, n))       # Q1 @ |z| = [|T⁻¹| |z|; c_mag·|z|]
    # The allowance of a step, K @ [|x|; |z|] = (r_abs + model_a·rowsum·1ᵀ)|x| + γ diag(μ)|z|, plus terms
    # in |u| (per sample, the same in every run: cu below) and in |y| (γ|M||y|).
    K = np.zeros((nhyp, n, 2 * n))
    for i, d in enumerate(design):
        XC[i, :n, :n], XC[i, :n, n:] = d["Tip"], -d["Tin"]
        XC[i, n:2 * n, :n], XC[i, n:2 * n, n:] = -d["Tin"], d["Tip"]
        XC[i, 2 * n, :n], XC[i, 2 * n, n:] = d["c_pos"], -d["c_neg"]
        XC[i, 2 * n + 1, :n], XC[i, 2 * n + 1, n:] = -d["c_neg"], d["c_pos"]
        TB[i, :n, :n], TB[i, :n, n:] = d["Tp"], -d["Tn"]
        TB[i, n:, :n], TB[i, n:, n:] = -d["Tn"], d["Tp"]
        Q1[i, :n], Q1[i, n] = d["Tia"], d["c_mag"]
        K[i, :, :n] = d["r_abs"] + d["model_a"] * d["rowsum"][:, None]
        K[i, :, n:] = gamma * np.diag(d["mu"])
    gTa = gamma * np.stack([d["Ta"] for d in design])  # γ|T|, for the reset's rounding slack
    mu2 = np.concatenate([col("mu"), col("mu")], axis=1)
    m, gma, e_rowsum = col("m"), gamma * col("ma"), col("e_rowsum")
    inv1me = 1.0 / (1.0 - per("e_norm"))
    h_e = per("h_e")
    gV = gamma * V
    half = (0.5 * (su.x_hi - su.x_lo))[:, None]
    box0 = np.concatenate([su.x_lo, su.x_hi])[:, None]

    t0 = time.perf_counter(), time.process_time()
    # What u adds to [z_lo; z_hi] at every sample: T B u + [k_lo; k_hi] ∓ (rowsum·model_b + γ|T B|)|u| ∓ γ k_abs.
    au = np.abs(su.u)[:, None, None, None]
    spread = (col("rowsum") * per("model_b")[:, :, None] + gamma * col("tb_abs")) * au + gamma * col("k_abs")
    tbu = col("tb") * su.u[:, None, None, None]
    cu = np.concatenate([tbu + col("k_lo") - spread, tbu + col("k_hi") + spread], axis=2)  # (samples, H, 2n, 1)
    plant = Plant(su, rng, runs)
    Zb = np.empty((nhyp, 2 * n, runs))      # [z_lo; z_hi]
    Gx = np.empty((nhyp, 2 * n + 2, runs))  # [x_lo; x_hi; cz_lo; cz_hi]
    P = np.empty((nhyp, n + 1, runs))       # [|T⁻¹||z|; c_mag·|z|]
    MZ = np.empty((nhyp, 2 * n, runs))      # [|x|; |z|]
    zmag = MZ[:, n:]
    xinf = np.empty((nhyp, runs))

    def reset(box, Z):
        """The bounds [z_lo; z_hi] of z = T x for the x boxes `box` (2n × r), rounding slack included."""
        np.matmul(TB, box, out=Z)
        sl = gTa @ np.maximum(np.abs(box[:n]), np.abs(box[n:]))
        Z[:, :n] -= sl
        Z[:, n:] += sl

    def derived(Z, G, Pz, zm, xi):
        """From [z_lo; z_hi]: |z|, [|T⁻¹||z|; c_mag·|z|], the ‖x‖∞ bound, [x_lo; x_hi; cz_lo; cz_hi]
        (the x bounds without their allowance)."""
        np.maximum(np.abs(Z[:, :n]), np.abs(Z[:, n:]), out=zm)
        np.matmul(Q1, zm, out=Pz)
        np.max(Pz[:, :n], axis=1, out=xi)
        xi *= inv1me
        np.matmul(XC, Z, out=G)

    reset(np.broadcast_to(box0, (2 * n, runs)), Zb)
    derived(Zb, Gx, P, zmag, xinf)
    Gx[:, :2 * n] = box0
    absbuf = np.empty((nhyp, 2 * n, runs))
    xmag = MZ[:, :n]
    sl = np.empty((nhyp, runs))
    t1 = np.empty((nhyp, runs))
    ylo = np.empty((nhyp, runs))
    yhi = np.empty((nhyp, runs))
    cons = np.empty((nhyp, runs), dtype=bool)
    c2 = np.empty((nhyp, runs), dtype=bool)
    rejected = np.zeros((nhyp, runs), dtype=bool)
    guarded = np.zeros((nhyp, runs), dtype=np.intp)
    cand = np.empty((nhyp, runs), dtype=bool)
    cnt = np.empty(runs, dtype=np.intp)
    decided = np.empty(runs, dtype=np.intp)
    slk = np.empty((nhyp, n, runs))
    tmp = np.empty((nhyp, n, runs))
    ym = np.empty((nhyp, n, runs))
    absy = np.empty(runs)
    Z4 = Zb.reshape(nhyp, 2, n, runs)
    wrong = total = 0
    for k in range(su.samples):
        truth, y = plant.measure(k)
        u = su.u[k]
        # 1. The envelope of y_k from the bounds of z_k (γ and H·(I − T⁻¹T) allowances included).
        np.multiply(xinf, h_e, out=sl)
        np.multiply(P[:, n], gamma, out=t1)
        sl += t1
        sl += gV
        np.subtract(Gx[:, 2 * n], sl, out=ylo)
        ylo -= V
        np.add(Gx[:, 2 * n + 1], sl, out=yhi)
        yhi += V
        np.less_equal(ylo, y, out=cons)
        np.less_equal(y, yhi, out=c2)
        cons &= c2
        # 2. Allowances on |x_k| and |z_k|: Sylvester residual, model accuracy, rounding.
        np.abs(Gx[:, :2 * n], out=absbuf)
        np.maximum(absbuf[:, :n], absbuf[:, n:], out=xmag)
        np.matmul(K, MZ, out=slk)
        np.abs(y, out=absy)
        np.multiply(absy, gma, out=tmp)
        slk += tmp
        # 3. The bounds of z_{k+1}: Λ z + T B u + M y ± (disturbance box, noise, allowances).
        np.multiply(y, m, out=ym)
        Zb *= mu2
        Zb += cu[k]
        np.subtract(ym, slk, out=tmp)
        ym += slk
        Z4[:, 0] += tmp
        Z4[:, 1] += ym
        # 4. The bounds of x_{k+1} (and of H x_{k+1} for the next test) from those of z_{k+1}.
        derived(Zb, Gx, P, zmag, xinf)
        np.multiply(xinf[:, None, :], e_rowsum, out=slk)
        np.multiply(P[:, :n], gamma, out=tmp)
        slk += tmp
        Gx[:, :n] -= slk
        Gx[:, n:2 * n] += slk
        # 5. Rejections; an inconsistent observer restarts from the hull of all bounds, widened.
        if not cons.all():
            inc = ~cons
            rejected |= inc
            if reinit != "never":
                idx = np.flatnonzero(inc.any(axis=0))
                Xs = Gx[:, :2 * n, idx]
                box = np.concatenate([Xs[:, :n].min(axis=0) - half, Xs[:, n:].max(axis=0) + half])
                sel = inc[:, None, idx]
                Zr = np.empty((nhyp, 2 * n, idx.size))
                reset(box, Zr)
                Zi = np.where(sel, Zr, Zb[:, :, idx])
                Gi = np.empty((nhyp, 2 * n + 2, idx.size))
                Pi = np.empty((nhyp, n + 1, idx.size))
                zmi = np.empty((nhyp, n, idx.size))
                xii = np.empty((nhyp, idx.size))
                derived(Zi, Gi, Pi, zmi, xii)
                Gi[:, :2 * n] = np.where(sel, box, Xs)
                Zb[:, :, idx] = Zi
                Gx[:, :, idx] = Gi
                P[:, :, idx] = Pi
                zmag[:, :, idx] = zmi
                xinf[:, idx] = xii
                guarded[:, idx] = np.where(inc[:, idx], k + glen, guarded[:, idx])
        # 6. The unique hypothesis neither rejected since the last instant nor in its guard.
        if k >= guard and (k - guard) % every == 0:
            np.less_equal(guarded, k, out=cand)
            cand &= ~rejected
            np.sum(cand, axis=0, out=cnt)
            np.argmax(cand, axis=0, out=decided)
            bad = decided != truth
            if undetermined_wrong:
                bad |= cnt != 1
                total += runs
            else:
                bad &= cnt == 1
                total += int(np.count_nonzero(cnt == 1))
            wrong += int(np.count_nonzero(bad))
            if reinit != "never":
                rejected[:] = False
        plant.advance(k)
    return (time.perf_counter() - t0[0], time.process_time() - t0[1]), wrong, total


# ---------------------------------------------------------------------------------------------------
# numba: the same work, compiled loops over runs and samples (scalars, no temporaries)
# ---------------------------------------------------------------------------------------------------

def numba_kernels():
    import numba

    @numba.njit(cache=False, inline='always')  # numba-level inlining: ~20 % faster, measured
    def plant_start(rng, n, nh, alo, ahi, plo, phi_hi, periodic, period, dur, x_lo, x_hi, sigma, amp, phase, x):
        for j in range(nh):
            amp[j] = alo[j] + (ahi[j] - alo[j]) * rng.random()
            phase[j] = plo[j] + (phi_hi[j] - plo[j]) * rng.random()
        off = (period if periodic else dur) * rng.random()
        for i in range(n):
            x[i] = x_lo[i] + (x_hi[i] - x_lo[i]) * rng.random()
        return off, sigma * rng.standard_normal()

    @numba.njit(cache=False, inline='always')  # numba-level inlining: ~20 % faster, measured
    def plant_advance(k, h, n, nh, truth, u, Ax, bx, Xi, rot, omega, amp, phase, x, xi, xnew):
        if k % 1000 == 0:
            t = k * h
            for j in range(nh):
                a = omega[j] * t + phase[j]
                xi[2 * j] = amp[j] * math.sin(a)
                xi[2 * j + 1] = amp[j] * math.cos(a)
        for i in range(n):
            s = bx[truth, i] * u
            for j in range(n):
                s += Ax[truth, i, j] * x[j]
            for j in range(2 * nh):
                s += Xi[truth, i, j] * xi[j]
            xnew[i] = s
        for i in range(n):
            x[i] = xnew[i]
        for j in range(nh):
            sn, cs = xi[2 * j], xi[2 * j + 1]
            cr, sr = rot[j, 0], rot[j, 1]
            xi[2 * j] = sn * cr + cs * sr
            xi[2 * j + 1] = cs * cr - sn * sr

    @numba.njit(cache=False)
    def luenberger(rng, runs, samples, h, U, hrow, Ax, bx, Xi, rot, omega, alo, ahi, plo, phi_hi,
                   periodic, period, inv_period, duty, dur, x_lo, x_hi, sigma, a_noise, drive,
                   A, B, L, window, guard, every):
        n = hrow.shape[0]
        nh = omega.shape[0]
        nhyp = A.shape[0]
        amp = np.empty(nh)
        phase = np.empty(nh)
        x = np.empty(n)
        xi = np.empty(2 * nh)
        xnew = np.empty(n)
        xh = np.empty((nhyp, n))
        xn = np.empty(n)
        ring = np.empty((nhyp, window))
        acc = np.empty(nhyp)
        wrong = 0
        total = 0
        for run in range(runs):
            off, v = plant_start(rng, n, nh, alo, ahi, plo, phi_hi, periodic, period, dur, x_lo, x_hi,
                                 sigma, amp, phase, x)
            for i in range(nhyp):
                for j in range(n):
                    xh[i, j] = 0.5 * (x_lo[j] + x_hi[j])
                acc[i] = 0.0
                for j in range(window):
                    ring[i, j] = 0.0
            for k in range(samples):
                t = k * h
                if periodic:
                    ph = (t - off) * inv_period
                    active = ph - math.floor(ph) < duty
                else:
                    active = t >= off
                truth = 1 if active else 0
                u = U[k]
                y = v
                for j in range(n):
                    y += hrow[j] * x[j]
                slot = k % window
                for i in range(nhyp):
                    r = y
                    for j in range(n):
                        r -= hrow[j] * xh[i, j]
                    acc[i] += r * r - ring[i, slot]
                    ring[i, slot] = r * r
                    for a in range(n):
                        s = B[i, a] * u + L[i, a] * r
                        for b in range(n):
                            s += A[i, a, b] * xh[i, b]
                        xn[a] = s
                    for a in range(n):
                        xh[i, a] = xn[a]
                if k >= guard and (k - guard) % every == 0:
                    best = 0
                    for i in range(1, nhyp):
                        if acc[i] < acc[best]:
                            best = i
                    if best != truth:
                        wrong += 1
                    total += 1
                plant_advance(k, h, n, nh, truth, u, Ax, bx, Xi, rot, omega, amp, phase, x, xi, xnew)
                v = a_noise * v + drive * rng.standard_normal()
        return wrong, total

    @numba.njit(cache=False, inline='always')  # numba-level inlining: ~20 % faster, measured
    def derived(i, n, zlo, zhi, zmag, s1z, Tia, c_mag, c_pos, c_neg, inv1me, xinf, czmag, czlo, czhi):
        """Observer i, from its z bounds: |z|, |T⁻¹||z|, the ‖x‖∞ bound and the bounds of c·z."""
        cm = 0.0
        cl = 0.0
        ch = 0.0
        for j in range(n):
            zmag[i, j] = max(abs(zlo[i, j]), abs(zhi[i, j]))
        best = 0.0
        for a in range(n):
            s = 0.0
            for j in range(n):
                s += Tia[i, a, j] * zmag[i, j]
            s1z[i, a] = s
            best = max(best, s)
        for j in range(n):
            cm += c_mag[i, j] * zmag[i, j]
            ch += c_pos[i, j] * zhi[i, j] - c_neg[i, j] * zlo[i, j]
            cl += c_pos[i, j] * zlo[i, j] - c_neg[i, j] * zhi[i, j]
        xinf[i] = best * inv1me[i]
        czmag[i] = cm
        czlo[i] = cl
        czhi[i] = ch

    @numba.njit(cache=False, inline='always')  # numba-level inlining: ~20 % faster, measured
    def reset(i, n, lo, hi, zlo, zhi, xlo, xhi, Tp, Tn, Ta, gamma):
        for a in range(n):
            sh = 0.0
            sl = 0.0
            sm = 0.0
            for b in range(n):
                sh += Tp[i, a, b] * hi[b] - Tn[i, a, b] * lo[b]
                sl += Tp[i, a, b] * lo[b] - Tn[i, a, b] * hi[b]
                sm += Ta[i, a, b] * max(abs(lo[b]), abs(hi[b]))
            zhi[i, a] = sh + gamma * sm
            zlo[i, a] = sl - gamma * sm
        for a in range(n):
            xlo[i, a] = lo[a]
            xhi[i, a] = hi[a]

    @numba.njit(cache=False)
    def interval(rng, runs, samples, h, U, hrow, Ax, bx, Xi, rot, omega, alo, ahi, plo, phi_hi,
                 periodic, period, inv_period, duty, dur, x_lo, x_hi, sigma, a_noise, drive,
                 mu, Tp, Tn, Ta, Tip, Tin, Tia, m, tb, tb_abs, c_pos, c_neg, c_mag, k_hi, k_lo, k_abs,
                 r_abs, rowsum, model_a, model_b, e_rowsum, inv1me, h_e, gamma, V,
                 guard, every, glen, reinit_on, undetermined_wrong):
        n = hrow.shape[0]
        nh = omega.shape[0]
        nhyp = mu.shape[0]
        amp = np.empty(nh)
        phase = np.empty(nh)
        x = np.empty(n)
        xi = np.empty(2 * nh)
        xnew = np.empty(n)
        zlo = np.empty((nhyp, n))
        zhi = np.empty((nhyp, n))
        xlo = np.empty((nhyp, n))
        xhi = np.empty((nhyp, n))
        zmag = np.empty((nhyp, n))
        s1z = np.empty((nhyp, n))
        s1 = np.empty(n)
        xmag = np.empty(n)
        xinf = np.empty(nhyp)
        czmag = np.empty(nhyp)
        czlo = np.empty(nhyp)
        czhi = np.empty(nhyp)
        cons = np.empty(nhyp, dtype=np.bool_)
        rejected = np.empty(nhyp, dtype=np.bool_)
        guarded = np.empty(nhyp, dtype=np.int64)
        lo = np.empty(n)
        hi = np.empty(n)
        wrong = 0
        total = 0
        for run in range(runs):
            off, v = plant_start(rng, n, nh, alo, ahi, plo, phi_hi, periodic, period, dur, x_lo, x_hi,
                                 sigma, amp, phase, x)
            for i in range(nhyp):
                reset(i, n, x_lo, x_hi, zlo, zhi, xlo, xhi, Tp, Tn, Ta, gamma)
                derived(i, n, zlo, zhi, zmag, s1z, Tia, c_mag, c_pos, c_neg, inv1me, xinf, czmag, czlo, czhi)
                rejected[i] = False
                guarded[i] = 0
            for k in range(samples):
                t = k * h
                if periodic:
                    ph = (t - off) * inv_period
                    active = ph - math.floor(ph) < duty
                else:
                    active = t >= off
                truth = 1 if active else 0
                u = U[k]
                y = v
                for j in range(n):
                    y += hrow[j] * x[j]
                any_inc = False
                for i in range(nhyp):
                    # 1. test y against the envelope of the bounds of z_k
                    slack = h_e[i] * xinf[i] + gamma * (czmag[i] + V)
                    ok = (czlo[i] - V - slack <= y) and (y <= czhi[i] + V + slack)
                    cons[i] = ok
                    if not ok:
                        rejected[i] = True
                        any_inc = True
                    # 2. allowances on |x_k|
                    ssum = 0.0
                    for j in range(n):
                        xmag[j] = max(abs(xlo[i, j]), abs(xhi[i, j]))
                        ssum += xmag[j]
                    model = model_a[i] * ssum + model_b[i] * abs(u)
                    for a in range(n):
                        s = 0.0
                        for b in range(n):
                            s += r_abs[i, a, b] * xmag[b]
                        s1[a] = s
                    # 3. z_{k+1}
                    for a in range(n):
                        common = tb[i, a] * u + m[i, a] * y
                        rnd = gamma * (mu[i, a] * zmag[i, a] + tb_abs[i, a] * abs(u)
                                       + abs(m[i, a]) * abs(y) + k_abs[i, a])
                        sl = s1[a] + rowsum[i, a] * model + rnd
                        zhi[i, a] = mu[i, a] * zhi[i, a] + common + k_hi[i, a] + sl
                        zlo[i, a] = mu[i, a] * zlo[i, a] + common + k_lo[i, a] - sl
                    # 4. x_{k+1} (and the next envelope's terms)
                    derived(i, n, zlo, zhi, zmag, s1z, Tia, c_mag, c_pos, c_neg, inv1me, xinf, czmag, czlo, czhi)
                    for a in range(n):
                        sh = 0.0
                        sl = 0.0
                        for b in range(n):
                            sh += Tip[i, a, b] * zhi[i, b] - Tin[i, a, b] * zlo[i, b]
                            sl += Tip[i, a, b] * zlo[i, b] - Tin[i, a, b] * zhi[i, b]
                        extra = e_rowsum[i, a] * xinf[i] + gamma * s1z[i, a]
                        xhi[i, a] = sh + extra
                        xlo[i, a] = sl - extra
                # 5. re-initialise the inconsistent observers from the hull, widened
                if any_inc and reinit_on:
                    for j in range(n):
                        l = xlo[0, j]
                        g = xhi[0, j]
                        for i in range(1, nhyp):
                            l = min(l, xlo[i, j])
                            g = max(g, xhi[i, j])
                        half = 0.5 * (x_hi[j] - x_lo[j])
                        lo[j] = l - half
                        hi[j] = g + half
                    for i in range(nhyp):
                        if not cons[i]:
                            reset(i, n, lo, hi, zlo, zhi, xlo, xhi, Tp, Tn, Ta, gamma)
                            derived(i, n, zlo, zhi, zmag, s1z, Tia, c_mag, c_pos, c_neg, inv1me, xinf, czmag,
                                    czlo, czhi)
                            guarded[i] = k + glen
                # 6. decide
                if k >= guard and (k - guard) % every == 0:
                    count = 0
                    which = -1
                    for i in range(nhyp):
                        if not rejected[i] and k >= guarded[i]:
                            count += 1
                            which = i
                    if count == 1:
                        if which != truth:
                            wrong += 1
                        total += 1
                    elif undetermined_wrong:
                        wrong += 1
                        total += 1
                    if reinit_on:
                        for i in range(nhyp):
                            rejected[i] = False
                plant_advance(k, h, n, nh, truth, u, Ax, bx, Xi, rot, omega, amp, phase, x, xi, xnew)
                v = a_noise * v + drive * rng.standard_normal()
        return wrong, total

    return luenberger, interval


def numba_args(su):
    n, nh = su.n, su.nh
    Ax = np.stack([p[:n, :n] for p in su.phi])
    bx = np.stack([p[:n, -1] for p in su.phi])
    Xi = np.stack([p[:n, n:n + 2 * nh] for p in su.phi])
    rot = np.array([[su.rot[2 * j, 2 * j], su.rot[2 * j, 2 * j + 1]] for j in range(nh)]).reshape(nh, 2)
    omega = np.array([x[3] for x in su.harm])
    alo = np.array([x[1] for x in su.harm])
    ahi = np.array([x[2] for x in su.harm])
    plo = np.array([x[4] for x in su.harm])
    phi_hi = np.array([x[5] for x in su.harm])
    periodic, period, on = su.switching_code()
    inv_period, duty = (1.0 / period, on / period) if periodic else (0.0, 0.0)
    sw = su.switching
    if periodic and sw["offset"] != "random":
        sys.exit("a fixed switching offset is not implemented in the numba loops")
    if not periodic and sw.get("at") != "random":
        sys.exit("a fixed switching instant is not implemented in the numba loops")
    dur = float(su.doc["simulation"]["duration"])
    return (su.h, su.u, su.hrow, Ax, bx, Xi, rot, omega, alo, ahi, plo, phi_hi, bool(periodic), period,
            inv_period, duty, dur, su.x_lo, su.x_hi, su.sigma, su.a_noise, su.drive)


def numba_luenberger(su, runs, seed, kernels):
    design = su.luenberger_design()
    _, dec, guard, every = su.decision("luenberger")
    window = max(int(round(float(dec["window"]) / su.h)), 1)
    A = np.stack([d[0] for d in design])
    B = np.stack([d[1] for d in design])
    L = np.stack([d[2] for d in design])
    common = numba_args(su)
    kernels[0](np.random.default_rng(seed), 1, 2, *common, A, B, L, window, guard, every)  # compile (not timed)
    t0 = time.perf_counter(), time.process_time()
    wrong, total = kernels[0](np.random.default_rng(seed), runs, su.samples, *common, A, B, L, window, guard, every)
    return (time.perf_counter() - t0[0], time.process_time() - t0[1]), wrong, total


def numba_interval(su, runs, seed, kernels):
    design = su.interval_design()
    _, dec, guard, every = su.decision("interval")
    reinit = dec.get("reinit", "on-inconsistency")
    if reinit not in ("on-inconsistency", "never"):
        sys.exit(f"reinit = {reinit!r} is not implemented here")
    glen = int(round(float(dec.get("reinit_guard", dec["guard"])) / su.h))
    st = lambda key: np.ascontiguousarray(np.stack([d[key] for d in design]))  # noqa: E731
    common = numba_args(su)
    consts = (st("mu"), st("Tp"), st("Tn"), st("Ta"), st("Tip"), st("Tin"), st("Tia"), st("m"), st("tb"),
              st("tb_abs"), st("c_pos"), st("c_neg"), st("c_mag"), st("k_hi"), st("k_lo"), st("k_abs"),
              st("r_abs"), st("rowsum"), st("model_a"), st("model_b"), st("e_rowsum"),
              1.0 / (1.0 - st("e_norm")), st("h_e"), design[0]["gamma"], su.V,
              guard, every, glen, reinit != "never", dec.get("undetermined", "error") == "error")
    kernels[1](np.random.default_rng(seed), 1, 2, *common, *consts)  # compile (not timed)
    t0 = time.perf_counter(), time.process_time()
    wrong, total = kernels[1](np.random.default_rng(seed), runs, su.samples, *common, *consts)
    return (time.perf_counter() - t0[0], time.process_time() - t0[1]), wrong, total


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bank", choices=["luenberger", "interval"], required=True)
    ap.add_argument("--runs", type=int, default=5000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--numba", action="store_true", help="the same loops compiled by numba")
    ap.add_argument("--plant", default=str(PLANT))
    ap.add_argument("--fault-size", type=float, default=None,
                    help="replace the magnitude of relative deviations (as dyndiag's --fault-size)")
    ap.add_argument("--disturbance-scale", type=float, default=1.0,
                    help="scale every harmonic amplitude and the bounds (as dyndiag's --disturbance-scale)")
    args = ap.parse_args()
    su = Setup(args.plant, args.fault_size, args.disturbance_scale)
    if args.numba:
        try:
            import numba
        except ImportError:
            print("numba unavailable")
            return 0
        kernels = numba_kernels()
        run = numba_luenberger if args.bank == "luenberger" else numba_interval
        dt, wrong, total = run(su, args.runs, args.seed, kernels)
        extra = f" numba {numba.__version__}"
    else:
        run = numpy_luenberger if args.bank == "luenberger" else numpy_interval
        dt, wrong, total = run(su, args.runs, args.seed)
        extra = ""
    print(f"ms_per_run {1000.0 * dt[0] / args.runs:.4f}")
    print(f"samples {su.samples}")
    print(f"cpu_ms_per_run {1000.0 * dt[1] / args.runs:.4f}")
    print(f"wrong_decisions {wrong} of {total} ({100.0 * wrong / max(total, 1):.1f} %)")
    print(f"versions numpy {np.__version__} control {control.__version__}{extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
