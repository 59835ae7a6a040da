"""c2d (zoh) and d2c (zoh) on random models against the matrix exponential in 40 digits, beside
scipy's cont2discrete: order 1 to 5; a third in states of units 10^-5..10^5, a third with sample
times down to 10^-6 of the modes.
    discretize.py SEED COUNT"""
import json, sys
import numpy as np, mpmath as mp, scipy.linalg as sl, scipy.signal as ss
from common import plantkit

mp.mp.dps = 40
rng = np.random.default_rng(int(sys.argv[1])); COUNT = int(sys.argv[2])
print('c2d (zoh), plantkit (pk) and scipy (sp), largest relative error of Ad and Bd:')

def mpexpm(M): return np.array(mp.expm(mp.matrix(M.tolist())).tolist(), dtype=float)
def mplogm(M): return np.array([[complex(x) for x in row] for row in mp.logm(mp.matrix(M.tolist())).tolist()]).real
cases = []
for c in range(COUNT):
    n = int(rng.integers(1, 6)); m = int(rng.integers(1, 3)); p = int(rng.integers(1, 3)); kind = c % 3
    A0 = rng.standard_normal((n, n)); B0 = rng.standard_normal((n, m)); C0 = rng.standard_normal((p, n)); D0 = rng.standard_normal((p, m))
    t = 10.0 ** rng.uniform(-5, 5, n) if kind == 1 else np.ones(n)
    Ts = 10.0 ** rng.uniform(-3, 0.5) if kind != 2 else 10.0 ** rng.uniform(-6, 2)
    T, Ti = np.diag(t), np.diag(1/t)
    cases.append(dict(op='c2d', method='zoh', A=T @ A0 @ Ti, B=T @ B0, C=C0 @ Ti, D=D0, Ts=Ts, t=t, A0=A0, B0=B0))
res = plantkit([dict(op=c['op'], method=c['method'], A=c['A'].tolist(), B=c['B'].tolist(), C=c['C'].tolist(), D=c['D'].tolist(), Ts=c['Ts']) for c in cases])
errs = {'pk': [], 'sp': []}; fails = 0
for c, line in zip(cases, res):
    n, m = c['B0'].shape
    M = np.zeros((n + m, n + m)); M[:n, :n] = c['A0'] * c['Ts']; M[:n, n:] = c['B0'] * c['Ts']
    E = mpexpm(M); Ad0, Bd0 = E[:n, :n], E[:n, n:]
    t = c['t']; Ti = np.diag(1 / t); T = np.diag(t)
    def err(Ad, Bd):
        a = Ti @ Ad @ T; b = Ti @ Bd
        return max(np.linalg.norm(a - Ad0) / np.linalg.norm(Ad0), np.linalg.norm(b - Bd0) / max(np.linalg.norm(Bd0), 1e-300))
    r = line
    if r['ok']: errs['pk'].append(err(np.array(r['A']), np.array(r['B'])))
    else: fails += 1; print('REFUSED', r['error'][:150])
    Ad, Bd, *_ = ss.cont2discrete((c['A'], c['B'], c['C'], c['D']), c['Ts'], method='zoh')
    errs['sp'].append(err(Ad, Bd))
for k, v in errs.items():
    v = np.array(v); print(f"{k}: median {np.median(v):.1e} max {v.max():.1e} >1e-10: {(v > 1e-10).sum()} of {len(v)}")
print('refused', fails)
print('d2c (zoh) of the exact zoh samples of random models, against the model:')
cases = []
for c in range(COUNT):
    n = int(rng.integers(1, 6)); m = int(rng.integers(1, 3)); kind = c % 3
    A0 = rng.standard_normal((n, n)); B0 = rng.standard_normal((n, m)); C0 = rng.standard_normal((1, n)); D0 = np.zeros((1, m))
    rho = max(abs(np.linalg.eigvals(A0))); Ts = rng.uniform(0.05, 2.5) / rho
    t = 10.0 ** rng.uniform(-5, 5, n) if kind == 1 else np.ones(n)
    if kind == 2: Ts *= 10.0 ** rng.uniform(-4, 0)
    M = np.zeros((n + m, n + m)); M[:n, :n] = A0 * Ts; M[:n, n:] = B0 * Ts
    E = mpexpm(M); T, Ti = np.diag(t), np.diag(1 / t)
    cases.append(dict(A=T @ E[:n, :n] @ Ti, B=T @ E[:n, n:], C=C0 @ Ti, D=D0, Ts=Ts, t=t, A0=A0, B0=B0))
lines = [json.dumps(dict(op='d2c', method='zoh', A=c['A'].tolist(), B=c['B'].tolist(), C=c['C'].tolist(), D=c['D'].tolist(), Ts=c['Ts'])) for c in cases]
res = plantkit([json.loads(l) for l in lines])
errs = [[] for _ in range(3)]; refused = 0
for i, (c, line) in enumerate(zip(cases, res)):
    r = line
    if not r['ok']: refused += 1; print('REFUSED', i % 3, r['error'][:160]); continue
    Ti, T = np.diag(1 / c['t']), np.diag(c['t'])
    a = Ti @ np.array(r['A']) @ T; b = Ti @ np.array(r['B'])
    errs[i % 3].append(max(np.linalg.norm(a - c['A0']) / np.linalg.norm(c['A0']), np.linalg.norm(b - c['B0']) / np.linalg.norm(c['B0'])))
for k in range(3):
    v = np.array(errs[k]); print(f"kind {k}: median {np.median(v):.1e} max {v.max():.1e} (>1e-8: {(v > 1e-8).sum()} of {len(v)})")
print('refused', refused)
print('d2c (zoh) of the exact zoh samples of stiff models (rates 1e-3 .. 10^1.5 per sample), against the model, beside scipy logm:')
cases = []
for c in range(COUNT):
    n = int(rng.integers(1, 6)); m = int(rng.integers(1, 3)); kind = c % 3
    rates = 10.0 ** rng.uniform(-3, 1.5, n)
    if kind == 2:
        V = np.eye(n) + 0.3 * rng.standard_normal((n, n)); A0 = V @ np.diag(-rates) @ np.linalg.inv(V)
    else:
        A0 = np.triu(rng.standard_normal((n, n)), 1); A0[np.diag_indices(n)] = -rates
        if kind == 1: P = np.eye(n)[rng.permutation(n)]; A0 = P @ A0 @ P.T
    B0 = rng.standard_normal((n, m))
    M = np.zeros((n + m, n + m)); M[:n, :n] = A0; M[:n, n:] = B0
    E = mpexpm(M)
    cases.append(dict(A=E[:n, :n], B=E[:n, n:], C=np.ones((1, n)), D=np.zeros((1, m)), E=E, A0=A0, B0=B0))
res = plantkit([dict(op='d2c', method='zoh', A=c['A'].tolist(), B=c['B'].tolist(), C=c['C'].tolist(), D=c['D'].tolist(), Ts=1.0) for c in cases])
errs = [[] for _ in range(3)]; sperr = [[] for _ in range(3)]; refused = 0
for i, (c, r) in enumerate(zip(cases, res)):
    n = c['A0'].shape[0]
    def err(a, b): return max(np.linalg.norm(a - c['A0']) / np.linalg.norm(c['A0']), np.linalg.norm(b - c['B0']) / np.linalg.norm(c['B0']))
    L = sl.logm(c['E']).real; sperr[i % 3].append(err(L[:n, :n], L[:n, n:]))
    if not r['ok']: refused += 1; print('REFUSED', i % 3, r['error'][:160]); continue
    errs[i % 3].append(err(np.array(r['A']), np.array(r['B'])))
for k, name in enumerate(['triangular', 'permuted', 'dense']):
    v, s = np.array(errs[k]), np.array(sperr[k])
    print(f"{name}: pk median {np.median(v):.1e} max {v.max():.1e}; scipy median {np.median(s):.1e} max {s.max():.1e}")
print('refused', refused)
