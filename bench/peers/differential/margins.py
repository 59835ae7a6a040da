"""margins on random single loops against their crossovers in 40 digits: the gain crossovers are the
positive real roots of |N(jw)|^2 - |D(jw)|^2, the phase crossovers those of Im N(jw) D(-jw) where
Re L(jw) < 0, with N and D from the characteristic polynomials of A - B C and A (mpmath). Kinds:
well scaled, lightly damped (damping 1e-4 .. 1e-2, frequencies over three decades), time units
10^-4 .. 10^4, states in units 10^-5 .. 10^5, and k / (s (s + a)) behind a lightly damped pair of
poles and a pair of zeros within 0.1 % .. 10 % of them (the phase swings across -180 and back
within a band narrower than the grid's spacing); and the zoh samples of the last two kinds (the
references from the sampled matrices, through z = (1 + jv) / (1 - jv), v = tan(w Ts / 2)). Loops with two crossovers within 1e-6 of each other
(tangencies, ill-posed) are left out.
    margins.py SEED COUNT"""
import sys
import numpy as np, mpmath as mp, scipy.linalg as sl, scipy.signal as ss
from common import plantkit

mp.mp.dps = 40
rng = np.random.default_rng(int(sys.argv[1])); COUNT = int(sys.argv[2])


def charpoly(M):
    """Coefficients of det(sI - M), highest first, in mp (from the 40-digit eigenvalues)."""
    n = M.rows
    if n == 0: return [mp.mpf(1)]
    ev = mp.eig(M, left=False, right=False)
    c = [mp.mpc(1)]
    for z in ev: c = [a - z * b for a, b in zip(c + [0], [0] + c)]
    return [mp.re(x) for x in c]


def on_axis(p):
    """p(jw) = R(w) + j I(w) as two real polynomials (highest first)."""
    k = len(p) - 1; R = [mp.mpf(0)] * (k + 1); I = [mp.mpf(0)] * (k + 1)
    for i, a in enumerate(p):
        d = k - i; jd = [1, 1j, -1, -1j][d % 4]
        if jd.real: R[i] = a * jd.real
        else: I[i] = a * jd.imag
    return R, I


def pmul(a, b):
    r = [mp.mpf(0)] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b): r[i + j] += x * y
    return r


def padd(a, b, sb=1):
    n = max(len(a), len(b)); a = [0] * (n - len(a)) + a; b = [0] * (n - len(b)) + b
    return [x + sb * y for x, y in zip(a, b)]


def positive_roots(p):
    while len(p) > 1 and abs(p[0]) <= 1e-35 * max(abs(x) for x in p): p = p[1:]
    if len(p) <= 1: return []
    r = mp.polyroots(p, maxsteps=400, extraprec=400)
    return sorted(float(mp.re(z)) for z in r if abs(mp.im(z)) <= 1e-25 * max(1, abs(z)) and mp.re(z) > 0)


cases = []
for c in range(COUNT):
    kind = c % 7; n = int(rng.integers(1, 7)); Ts = 0.0
    base = {5: 1, 6: 4}.get(kind, kind)  # the discrete kinds: zoh samples of the loops of kinds 1 and 4
    if base == 4:  # a lightly damped pair of poles beside a pair of zeros, behind k / (s (s + a))
        wp = 10.0 ** rng.uniform(-1, 2); wz = wp * (1 + 10.0 ** rng.uniform(-3, -1) * rng.choice([-1, 1]))
        zp, zz = 10.0 ** rng.uniform(-4, -2, 2); a = 10.0 ** rng.uniform(-1, 1)
        num = np.polymul([1, 2 * zz * wz, wz * wz], [10.0 ** rng.uniform(-1, 2) * wp * wp / (wz * wz)])
        den = np.polymul(np.polymul([1, 2 * zp * wp, wp * wp], [1, a]), [1, 0])
        A0, B0, C0, _ = ss.tf2ss(num, den); n = A0.shape[0]
    if base == 1:
        n = 2 * int(rng.integers(1, 4)); A0 = np.zeros((n, n))
        for k in range(0, n, 2):
            w = 10.0 ** rng.uniform(-1, 2); z = 10.0 ** rng.uniform(-4, -2)
            A0[k:k + 2, k:k + 2] = [[-z * w, w], [-w, -z * w]]
        V = np.eye(n) + 0.3 * rng.standard_normal((n, n)); A0 = V @ A0 @ np.linalg.inv(V)
    elif base != 4:
        A0 = rng.standard_normal((n, n)) - rng.uniform(0, 1.5) * np.eye(n)
    if base != 4:
        B0 = rng.standard_normal((n, 1)); C0 = rng.standard_normal((1, n)) * 10.0 ** rng.uniform(-0.5, 1.5)
    D0 = np.zeros((1, 1)) if rng.uniform() < 0.7 or base == 4 else rng.uniform(-0.5, 0.5, (1, 1))
    if kind >= 5:  # sampled so that the fastest pole is at 0.05 .. 2.5 rad per sample
        Ts = rng.uniform(0.05, 2.5) / max(abs(np.linalg.eigvals(A0)))
        M = np.zeros((n + 1, n + 1)); M[:n, :n] = A0 * Ts; M[:n, n:] = B0 * Ts
        E = sl.expm(M); A0, B0 = E[:n, :n], E[:n, n:]
    A, B, C, tw = A0, B0, C0, 1.0
    if kind == 2: tw = 10.0 ** rng.uniform(-4, 4); A, B = A0 * tw, B0 * tw
    if kind == 3:
        t = 10.0 ** rng.uniform(-5, 5, n); A, B, C = np.diag(t) @ A0 @ np.diag(1 / t), np.diag(t) @ B0, C0 @ np.diag(1 / t)
    # the references on the well-scaled loop (frequencies times tw for kind 2)
    Am, Bm, Cm = mp.matrix(A0.tolist()), mp.matrix(B0.tolist()), mp.matrix(C0.tolist())
    den = charpoly(Am); num = padd(charpoly(Am - Bm * Cm), [(mp.mpf(D0[0, 0]) - 1) * x for x in den])
    if Ts == 0:
        Nr, Ni = on_axis(num); Dr, Di = on_axis(den)
        gain = padd(padd(pmul(Nr, Nr), pmul(Ni, Ni)), padd(pmul(Dr, Dr), pmul(Di, Di)), -1)
        phase = padd(pmul(Ni, Dr), pmul(Nr, Di), -1)
        L = lambda w: complex(mp.polyval(num, 1j * w) / mp.polyval(den, 1j * w))
        gw = positive_roots(gain)
        pw = [w for w in positive_roots(phase) if L(w).real < 0]
        if abs(mp.polyval(den, 0)) > 1e-30 and L(0.0).real < 0: pw = [0.0] + pw  # (a pole at 0: no crossover there)
    else:
        # z = e^(jw Ts) = (1 + jv) / (1 - jv), v = tan(w Ts / 2): p(z) (1 - jv)^n is a polynomial in v.
        def in_v(p):
            q = [mp.mpc(0)]
            for i, a in enumerate(p):
                d = len(p) - 1 - i; t = [mp.mpc(a)]
                for _ in range(d): t = pmul(t, [mp.mpc(0, 1), mp.mpc(1)])
                for _ in range(n - d): t = pmul(t, [mp.mpc(0, -1), mp.mpc(1)])
                q = padd(q, t)
            return q
        qn, qd = in_v(num), in_v(den)
        conj = lambda q: [mp.conj(x) for x in q]
        gain = [mp.re(x) for x in padd(pmul(qn, conj(qn)), pmul(qd, conj(qd)), -1)]
        phase = [mp.im(x) for x in pmul(qn, conj(qd))]
        L = lambda w: complex(mp.polyval(num, mp.expj(w * Ts)) / mp.polyval(den, mp.expj(w * Ts)))
        to_w = lambda v: 2 * np.arctan(v) / Ts
        gw = [to_w(v) for v in positive_roots(gain)]
        pw = [to_w(v) for v in positive_roots(phase)]
        pw = [w for w in pw if L(w).real < 0]
        if abs(mp.polyval(den, 1)) > 1e-30 and L(0.0).real < 0: pw = [0.0] + pw
        if abs(mp.polyval(den, -1)) > 1e-30 and L(np.pi / Ts).real < 0: pw = pw + [np.pi / Ts]
    allw = sorted(gw + pw)
    if any(b - a <= 1e-6 * max(b, 1e-300) for a, b in zip(allw, allw[1:])): continue
    cases.append(dict(kind=kind, A=A, B=B, C=C, D=D0, Ts=Ts, tw=tw, gw=[w * tw for w in gw], pw=[w * tw for w in pw],
                      gm=[1 / abs(L(w)) for w in pw], pm=[(np.degrees(np.angle(L(w))) + 360) % 360 - 180 for w in gw]))

res = plantkit([dict(op='margins', A=c['A'].tolist(), B=c['B'].tolist(), C=c['C'].tolist(), D=c['D'].tolist(), Ts=c['Ts']) for c in cases])
names = ['well scaled', 'lightly damped', 'time units 1e+-4', 'state units 1e+-5', 'notch beside a resonance',
         'discrete, lightly damped', 'discrete, notch beside a resonance']
stats = {k: dict(n=0, refused=0, gmiss=0, gextra=0, pmiss=0, pextra=0, werr=0.0, pmerr=0.0, gmerr=0.0) for k in range(7)}
for c, r in zip(cases, res):
    s = stats[c['kind']]; s['n'] += 1
    if not r['ok']: s['refused'] += 1; print('REFUSED', names[c['kind']], r['error'][:150]); continue
    def match(ref, got, vref, vget, key, what):
        used = set()
        for w, v in zip(ref, vref):
            j = min(range(len(got)), key=lambda j: abs(got[j] - w), default=None)
            if j is None or abs(got[j] - w) > 1e-6 * max(w, 1e-12) + (1e-300 if w else 1e-12): s[key + 'miss'] += 1; print('MISSED', what, names[c['kind']], w, 'got', got); continue
            used.add(j); s['werr'] = max(s['werr'], abs(got[j] - w) / max(w, 1e-300) if w else abs(got[j]))
            if what == 'phase margin': s['pmerr'] = max(s['pmerr'], abs(vget[j] - v) / 180)
            else: s['gmerr'] = max(s['gmerr'], abs(vget[j] - v) / abs(v))
        extra = len(got) - len(used)
        if extra: s[key + 'extra'] += extra; print('EXTRA', what, names[c['kind']], 'ref', ref, 'got', got)
    match(c['gw'], [g[0] for g in r['gain']], c['pm'], [g[1] for g in r['gain']], 'g', 'phase margin')
    match(c['pw'], [p[0] for p in r['phase']], c['gm'], [p[1] for p in r['phase']], 'p', 'gain margin')
print('kind: loops, refused, gain crossovers missed/extra, phase crossovers missed/extra, largest relative error of the frequencies, of the phase margins (/180), of the gain margins')
for k in range(7):
    s = stats[k]
    print(f"{names[k]}: {s['n']}, {s['refused']}, {s['gmiss']}/{s['gextra']}, {s['pmiss']}/{s['pextra']}, {s['werr']:.1e}, {s['pmerr']:.1e}, {s['gmerr']:.1e}")
