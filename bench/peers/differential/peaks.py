"""Peaks that a grid or an ill-conditioned eigenvalue problem misses, against closed forms and
40-digit references: (1) hinf_norm of G = (s^2 + a1 s + a0) / (s^2 + b1 s + b0) whose peak is
1e-10 .. 1e-2 above |G(inf)| = 1, far above the poles, each in a random basis (the closed form,
from the coefficients of the rounded matrices in 40 digits:
the largest of |G|^2 = (x^2 + N1 x + N2) / (x^2 + D1 x + D2) at the positive roots of
(D1 - N1) x^2 + 2 (D2 - N2) x + N1 D2 - N2 D1, x = w^2); (2) the gain crossing of the same at
|G| = |D| = 1, at w^2 = (D2 - N2) / (N1 - D1); (3) step_info of second-order models with
zeta = 1e-4 .. 1e-1 (overshoot exp(-pi zeta / sqrt(1 - zeta^2)), peak time pi / w_d, and the
settling time: the root of |y - 1| = 0.02 after the last crest that leaves the band, in 40 digits).
    peaks.py SEED COUNT"""
import sys
import numpy as np, mpmath as mp
from common import plantkit

mp.mp.dps = 40
rng = np.random.default_rng(int(sys.argv[1])); COUNT = int(sys.argv[2])


def biproper():
    b0 = 10 ** rng.uniform(-1, 1); b1 = 10 ** rng.uniform(-1.5, 0.5) * np.sqrt(b0)
    a0 = b0 * 10 ** rng.uniform(-2, 0)
    a1 = np.sqrt(max(b1 * b1 - 2 * b0 + 2 * a0 + 10 ** rng.uniform(-10, -2) * b0, 1e-12))
    return a1, a0, b1, b0


def peak_and_crossing(a1, a0, b1, b0):
    N1, N2, D1, D2 = a1 * a1 - 2 * a0, a0 * a0, b1 * b1 - 2 * b0, b0 * b0
    f = lambda x: (x * x + N1 * x + N2) / (x * x + D1 * x + D2)
    c2, c1, c0 = D1 - N1, 2 * (D2 - N2), N1 * D2 - N2 * D1
    best = max(mp.mpf(1), f(0))
    disc = c1 * c1 - 4 * c2 * c0
    if disc >= 0:
        for sg in (1, -1):
            x = (-c1 + sg * mp.sqrt(disc)) / (2 * c2)
            if x > 0: best = max(best, f(x))
    xc = (D2 - N2) / (N1 - D1)
    if not xc > 0: return mp.sqrt(best), None, None
    w = mp.sqrt(xc); s = mp.mpc(0, w)
    r = abs((s * s + a1 * s + a0) / (s * s + b1 * s + b0) - 1)  # |G - D| at the crossing
    return mp.sqrt(best), w, r


def basis(A, B, C):
    T = rng.standard_normal((2, 2)); Ti = np.linalg.inv(T)
    return (Ti @ A @ T).tolist(), (Ti @ B).tolist(), (C @ T).tolist(), np.linalg.cond(T)


worst_h = worst_c = 0.0; missed = extra = 0; reqs = []; refs = []
for k in range(COUNT):
    a1, a0, b1, b0 = biproper()
    A = np.array([[0, 1.0], [-b0, -b1]]); B = np.array([[0.0], [1.0]]); C = np.array([[a0 - b0, a1 - b1]])
    Ab, Bb, Cb, cond = basis(A, B, C)
    # The reference from the matrices as rounded in the new basis: G = 1 + C adj(sI - A) B / det(sI - A).
    (p, q), (u, v) = [[mp.mpf(x) for x in row] for row in Ab]
    g, h = mp.mpf(Bb[0][0]), mp.mpf(Bb[1][0]); c1, c2 = mp.mpf(Cb[0][0]), mp.mpf(Cb[0][1])
    B1, B0 = -(p + v), p * v - q * u
    pk, wc, r = peak_and_crossing(B1 + c1 * g + c2 * h, B0 + c1 * (-v * g + q * h) + c2 * (u * g - p * h), B1, B0)
    reqs += [{"op": "hinf", "A": Ab, "B": Bb, "C": Cb, "D": [[1.0]]}, {"op": "crossings", "A": Ab, "B": Bb, "C": Cb, "D": [[1.0]]}]
    refs.append((pk, wc, r, cond))
out = plantkit(reqs)
unresolvable = 0
for (pk, wc, r, cond), h, c in zip(refs, out[0::2], out[1::2]):
    tol = 0.0  # the references are those of the rounded matrices
    e = max(0.0, abs(h["X"] - float(pk)) / float(pk) - tol)
    # (beyond 2 rtol only where the basis is ill-conditioned: G(jw) itself is then evaluated to
    # about eps cond(T)^2, 1e-8 relative for cond(T) = 1.9e3)
    if e > 4e-9: print("   hinf beyond 2 rtol:", h["X"], "against", mp.nstr(pk, 17), "cond T %.3g" % cond)
    worst_h = max(worst_h, e)
    xs = c["X"] if c["ok"] else []
    # A crossing is resolvable in double precision only where |G| - 1 leaves rounding around it:
    # where |G - D| <= 1e-6 at the crossing (|G| - 1 is then of order |G - D|^2; plantkit leaves
    # those out, docs/frequency.md), or where |G| rises less than 1e-12 above 1 at all, it is not.
    # Beyond, |G| - 1 varies by about |G - D|^2 over the crossing's octave: the crossing to about
    # eps / |G - D|^2.
    if wc is None or r <= 1e-6 or pk - 1 < 1e-12:
        unresolvable += wc is not None; continue
    if not xs: missed += 1; continue
    extra += len(xs) - 1
    worst_c = max(worst_c, max(0.0, min(abs(x - float(wc)) for x in xs) / float(wc) - tol - 8e-16 / float(r) ** 2))
print(f"hinf_norm, a peak just above |D| (rtol 1e-9): {COUNT} models, largest relative error {worst_h:.1e}")
print(f"gain crossings at |D|: missed {missed}, extra {extra}, largest relative error beyond the conditioning {worst_c:.1e} "
      f"({unresolvable} unresolvable crossings left out)")

worst = {"overshoot": 0.0, "peak_time": 0.0, "settling": 0.0}; reqs = []; refs = []
for k in range(max(COUNT // 10, 4)):
    z = 10 ** rng.uniform(-4, -1); wn = 10 ** rng.uniform(-1, 1)
    A = [[0, 1.0], [-wn * wn, -2 * z * wn]]; B = [[0.0], [wn * wn]]; C = [[1.0, 0.0]]
    reqs.append({"op": "stepinfo", "A": A, "B": B, "C": C, "D": [[0.0]]})
    refs.append((mp.mpf(z), mp.mpf(wn)))
for (z, wn), r in zip(refs, plantkit(reqs)):
    wd = wn * mp.sqrt(1 - z * z); phi = mp.atan(z / mp.sqrt(1 - z * z))
    e = lambda t: mp.exp(-z * wn * t) * mp.cos(wd * t - phi) / mp.sqrt(1 - z * z)  # y - 1 = -e
    # the crests of |y - 1| are at wd t = k pi, where it is exp(-z wn t): the last above 0.02, then
    # the root of |y - 1| = 0.02 before the next zero of y - 1, at wd t = k pi + pi / 2 + phi
    kc = int(mp.floor(wd * mp.log(50) / (z * wn * mp.pi)))
    tc = kc * mp.pi / wd
    ts = mp.findroot(lambda t: abs(e(t)) - mp.mpf("0.02"), (tc, (kc * mp.pi + mp.pi / 2 + phi) / wd), solver="anderson")
    worst["overshoot"] = max(worst["overshoot"], abs(r["overshoot"] - float(100 * mp.exp(-mp.pi * z / mp.sqrt(1 - z * z)))) / 100)
    worst["peak_time"] = max(worst["peak_time"], abs(r["peak_time"] - float(mp.pi / wd)) * float(wn))
    if z > 1e-4: worst["settling"] = max(worst["settling"], abs(r["settling"] - float(ts)) / float(ts))
print("step_info, zeta 1e-4..1e-1: largest relative errors: overshoot {overshoot:.1e}, peak time (x wn) {peak_time:.1e}, settling time {settling:.1e}".format(**worst))
