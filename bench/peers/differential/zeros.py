"""zeros (invariant zeros of square models) and transfer_function (SISO: zeros, poles, gain) on random
models against 50-digit references: the roots of det([sI - A, -B; C, D]), interpolated in mpmath
from its values at n + 1 points on a circle (an inverse DFT), and the eigenvalues of A. Kinds:
SISO and 2 x 2, well scaled, states in units 10^-5 .. 10^5, time units 10^-4 .. 10^4, D != 0, and
companion forms of relative degree 2 .. n with poles and zeros over 10^-2 .. 10^2.
    zeros.py SEED COUNT"""
import sys
import numpy as np, mpmath as mp
from common import plantkit

mp.mp.dps = 50
rng = np.random.default_rng(int(sys.argv[1])); COUNT = int(sys.argv[2])


def det_poly(A, B, C, D):
    """Coefficients (highest first) of det([sI - A, -B; C, D]) in mp."""
    n, m = B.shape
    Am, Bm, Cm, Dm = (mp.matrix(X.tolist()) if X.size else None for X in (A, B, C, D))
    N = n + 1; r = mp.mpf(max(1.0, np.abs(np.linalg.eigvals(A)).max()))
    vals = []
    for k in range(N):
        s = r * mp.expjpi(mp.mpf(2 * k) / N)
        P = mp.matrix(n + m, n + m)
        for i in range(n):
            for j in range(n): P[i, j] = (s if i == j else 0) - Am[i, j]
            for j in range(m): P[i, n + j] = -Bm[i, j]
        for i in range(m):
            for j in range(n): P[n + i, j] = Cm[i, j]
            for j in range(m): P[n + i, n + j] = Dm[i, j]
        vals.append(mp.det(P))
    # p(s) = sum c_k s^k: c_k = (1/N) sum_j p(s_j) (r w^j)^-k
    c = [mp.re(sum(vals[j] * mp.expjpi(-mp.mpf(2 * j * k) / N) for j in range(N)) / N / r ** k) for k in range(N)]
    return c[::-1]


def trim(c):
    big = max(abs(x) for x in c)
    while len(c) > 1 and abs(c[0]) <= mp.mpf(10) ** -40 * big: c = c[1:]
    return c


def roots(c):
    c = trim(c)
    if len(c) <= 1: return []
    return [complex(z) for z in mp.polyroots(c, maxsteps=500, extraprec=500)]


def match_err(ref, got):
    """Largest relative distance from each reference zero to the nearest unused computed one."""
    if len(ref) != len(got): return None
    got = list(got); e = 0.0
    for z in sorted(ref, key=abs):
        j = min(range(len(got)), key=lambda j: abs(got[j] - z)); e = max(e, abs(got[j] - z) / max(abs(z), 1e-300)); got.pop(j)
    return e


names = ['SISO', 'SISO, D != 0', '2 x 2', 'SISO, state units 1e+-5', 'SISO, time units 1e+-4', '2 x 2, state units 1e+-5', 'SISO companion form, relative degree 2 .. n, poles and zeros 10^-2 .. 10^2']
cases = []
for c in range(COUNT):
    kind = c % 7; n = int(rng.integers(1, 7)); m = 2 if kind in (2, 5) else 1
    A = rng.standard_normal((n, n)); B = rng.standard_normal((n, m)); C = rng.standard_normal((m, n))
    if kind == 6:
        n = int(rng.integers(2, 8)); d = int(rng.integers(0, n - 1))
        den = np.poly(-10.0 ** rng.uniform(-2, 2, n) * rng.choice([1, -1], n)); num = np.poly(-10.0 ** rng.uniform(-2, 2, d) * rng.choice([1, -1], d))
        A = np.zeros((n, n)); A[0, :] = -den[1:]; A[1:, :-1] = np.eye(n - 1)
        B = np.zeros((n, 1)); B[0, 0] = 1.0; C = np.zeros((1, n)); C[0, n - 1 - d:] = num
    D = rng.standard_normal((m, m)) if kind == 1 else np.zeros((m, m))
    p = det_poly(A, B, C, D)
    ref = roots(p)
    # the references of ill-conditioned zeros are not comparable: keep well-separated ones
    if any(abs(a - b) <= 1e-3 * max(abs(a), abs(b)) for i, a in enumerate(ref) for b in ref[i + 1:]): continue
    poles = [complex(z) for z in mp.eig(mp.matrix(A.tolist()), left=False, right=False)]
    p = trim(p); gain = float(p[0])
    t, tw = np.ones(n), 1.0
    if kind in (3, 5): t = 10.0 ** rng.uniform(-5, 5, n)
    if kind == 4: tw = 10.0 ** rng.uniform(-4, 4)
    T, Ti = np.diag(t), np.diag(1 / t)
    cases.append(dict(kind=kind, A=T @ A @ Ti * tw, B=T @ B * tw, C=C @ Ti, D=D, ref=[z * tw for z in ref],
                      poles=[z * tw for z in poles], gain=gain * tw ** (n - (len(p) - 1))))
res = plantkit([dict(op='zeros', A=c['A'].tolist(), B=c['B'].tolist(), C=c['C'].tolist(), D=c['D'].tolist()) for c in cases])
tfs = plantkit([dict(op='tf', A=c['A'].tolist(), B=c['B'].tolist(), C=c['C'].tolist(), D=c['D'].tolist()) if c['B'].shape[1] == 1 else dict(op='none') for c in cases])
st = {k: dict(n=0, count=0, errs=[], tf=[], gain=[]) for k in range(7)}
for c, r, t in zip(cases, res, tfs):
    s = st[c['kind']]; s['n'] += 1
    if not r['ok']: print('REFUSED', names[c['kind']], r['error'][:150]); s['count'] += 1; continue
    got = [complex(a, b) for a, b in r['X']]
    e = match_err(c['ref'], got)
    if e is None: s['count'] += 1; print('COUNT', names[c['kind']], len(c['ref']), 'ref', len(got), 'got', np.round(c['ref'], 4), np.round(got, 4)); continue
    s['errs'].append(e)
    if c['B'].shape[1] == 1 and t.get('ok'):
        ez = match_err(c['ref'], [complex(a, b) for a, b in t['zeros']])
        ep = match_err(c['poles'], [complex(a, b) for a, b in t['poles']])
        s['tf'].append(max(x if x is not None else 1.0 for x in (ez, ep)))
        if c['gain']: s['gain'].append(abs(t['gain'] - c['gain']) / abs(c['gain']))
print('kind: models, wrong count or refused, zeros: median and largest relative error; transfer_function: zeros and poles, gain')
for k in range(7):
    s = st[k]; e = np.array(s['errs'] or [0]); f = np.array(s['tf'] or [0]); g = np.array(s['gain'] or [0])
    print(f"{names[k]}: {s['n']}, {s['count']}, {np.median(e):.1e} {e.max():.1e}; tf {f.max():.1e}, gain {g.max():.1e}")
