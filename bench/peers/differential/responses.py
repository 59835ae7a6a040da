"""hinf_norm and step_response on random models against references computed on the well-scaled
model, beside python-control's norm(sys, inf) (SLICOT ab13dd) and scipy's lsim: order 1 to 6, 1 to 2
inputs and outputs; a quarter in states of units 10^-5..10^5, a quarter with time in a unit 10^+-4
times larger (A and B scaled: the norm is the same, the peak frequency and the times scale), a
quarter lightly damped (a pole pair of damping 1e-4..1e-2). References: the H-infinity norm from a
dense frequency grid with the poles' frequencies, each local peak refined by golden-section search
(double precision on the well-scaled model); the step response from the matrix exponential of
[A B; 0 0] t in 40 digits.
    responses.py SEED COUNT"""
import json, sys
import numpy as np, mpmath as mp, scipy.signal as ss, scipy.optimize as so
from common import plantkit

mp.mp.dps = 40
rng = np.random.default_rng(int(sys.argv[1])); COUNT = int(sys.argv[2])
try:
    import control
except ImportError:
    control = None


def gain(A, B, C, D, w, disc):
    z = np.exp(1j * w) if disc else 1j * w
    G = C @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B) + D
    return np.linalg.svd(G, compute_uv=False)[0]


def hinf_ref(A, B, C, D, disc):
    ev = np.linalg.eigvals(A)
    if disc:
        cand = np.concatenate([np.linspace(0, np.pi, 4001), np.abs(np.angle(ev))])
    else:
        r = np.abs(ev); lo, hi = np.log10(max(r.min(), 1e-12)) - 3, np.log10(max(r.max(), 1e-12)) + 3
        cand = np.concatenate([[0.0], np.logspace(lo, hi, 4001), np.abs(ev.imag), r])
    cand = np.unique(cand)
    g = np.array([gain(A, B, C, D, w, disc) for w in cand])
    best = max(g.max(), np.linalg.svd(D, compute_uv=False)[0] if not disc else 0)
    for i in np.argsort(-g)[:12]:
        a = cand[max(i - 1, 0)]; b = cand[min(i + 1, len(cand) - 1)]
        if b <= a: continue
        res = so.minimize_scalar(lambda w: -gain(A, B, C, D, w, disc), bounds=(a, b), method='bounded',
                                 options={'xatol': 1e-14 * max(b, 1e-300)})
        best = max(best, -res.fun)
    return best


def model(c):
    n = int(rng.integers(1, 7)); m = int(rng.integers(1, 3)); p = int(rng.integers(1, 3)); kind = c % 4; disc = (c // 4) % 3 == 2
    A0 = rng.standard_normal((n, n))
    if kind == 3 and n >= 2:  # a lightly damped pair
        z = 10.0 ** rng.uniform(-4, -2); w = rng.uniform(0.5, 2)
        A0[:2, :2] = [[-z * w, w], [-w, -z * w]]; A0[2:, :2] = 0
    if disc:
        A0 = A0 / (max(abs(np.linalg.eigvals(A0))) * rng.uniform(1.02, 2))
        if kind == 3 and n >= 2: A0[:2, :2] = 0.999 * np.array([[np.cos(0.7), np.sin(0.7)], [-np.sin(0.7), np.cos(0.7)]])
    else:
        sh = max(np.linalg.eigvals(A0).real)
        if kind != 3 or n < 2: A0 = A0 - (sh + rng.uniform(0.05, 1)) * np.eye(n)
        elif sh >= 0: A0[2:, 2:] -= (sh + 0.5) * np.eye(n - 2)
    B0 = rng.standard_normal((n, m)); C0 = rng.standard_normal((p, n)); D0 = rng.standard_normal((p, m)) * (c % 2)
    if kind == 3 and n >= 2: B0[:2] *= 1e-2  # a resonance of modest height
    t = 10.0 ** rng.uniform(-5, 5, n) if kind == 1 else np.ones(n)
    alpha = 10.0 ** rng.uniform(-4, 4) if kind == 2 and not disc else 1.0
    T, Ti = np.diag(t), np.diag(1 / t)
    return dict(A=alpha * T @ A0 @ Ti, B=alpha * T @ B0, C=C0 @ Ti, D=D0, Ts=1.0 if disc else 0.0, alpha=alpha,
                base=(A0, B0, C0, D0), kind=kind, disc=disc)


cases = [model(c) for c in range(COUNT)]
res = plantkit([dict(op='hinf', A=c['A'].tolist(), B=c['B'].tolist(), C=c['C'].tolist(), D=c['D'].tolist(), Ts=c['Ts']) for c in cases])
worst = {}
for c, r in zip(cases, res):
    ref = hinf_ref(*c['base'], c['disc'])
    key = ('d' if c['disc'] else 'c') + str(c['kind'])
    e = abs(r['X'] - ref) / ref if r['ok'] else float('inf')
    if not r['ok']: print('REFUSED', key, r['error'][:200])
    e_ct = float('nan')
    if control is not None:
        try:
            s = control.ss(c['A'], c['B'], c['C'], c['D'], True if c['disc'] else 0)
            s.dt = 1.0 if c['disc'] else 0
            e_ct = abs(control.norm(s, p='inf') - ref) / ref
        except Exception:
            e_ct = float('inf')
    if e > 1e-8: print('hinf', key, f'plantkit {r.get("X")} reference {ref} rel {e:.1e}')
    wk = worst.setdefault(key, [0, 0]); wk[0] = max(wk[0], e); wk[1] = max(wk[1], e_ct)
print('hinf_norm, largest relative error (plantkit at rtol 1e-9, python-control) by kind (c/d; 0 plain, 1 state units, 2 time unit, 3 lightly damped):')
for k, v in sorted(worst.items()): print(f"  {k}: plantkit {v[0]:.1e} python-control {v[1]:.1e}")

# Step responses of the continuous models at 12 times over their settling, in the model's time unit.
cont = [c for c in cases if not c['disc']]
for c in cont:
    A0 = c['base'][0]; slow = min(abs(np.linalg.eigvals(A0).real)); c['t'] = list(np.linspace(0, min(7 / slow, 200), 12) / c['alpha'])
res = plantkit([dict(op='step', A=c['A'].tolist(), B=c['B'].tolist(), C=c['C'].tolist(), D=c['D'].tolist(), t=c['t']) for c in cont])
worst = {}
for c, r in zip(cont, res):
    A0, B0, C0, D0 = c['base']; n, m = B0.shape
    Y = np.zeros((len(c['t']), C0.shape[0], m))
    for k, tk in enumerate(c['t']):
        M = np.zeros((n + m, n + m)); M[:n, :n] = A0; M[:n, n:] = B0
        E = np.array(mp.expm(mp.matrix((M * tk * c['alpha']).tolist())).tolist(), dtype=float)
        Y[k] = C0 @ E[:n, n:] + D0
    scale = np.abs(Y).max()
    key = 'c' + str(c['kind'])
    e = max(np.abs(np.array(r['X'][j]).T - Y[:, :, j]).max() for j in range(m)) / scale if r['ok'] else float('inf')
    if not r['ok']: print('REFUSED step', key, r['error'][:200])
    try:
        e_sp = 0.0
        for j in range(m):
            U = np.zeros((len(c['t']), m)); U[:, j] = 1.0
            y = ss.lsim((c['A'], c['B'], c['C'], c['D']), U, c['t'], interp=False)[1].reshape(len(c['t']), -1)
            e_sp = max(e_sp, np.abs(y - Y[:, :, j]).max() / scale)
    except Exception:
        e_sp = float('inf')
    wk = worst.setdefault(key, [0, 0]); wk[0] = max(wk[0], e); wk[1] = max(wk[1], e_sp)
print('step_response, largest error relative to max |y| (plantkit, scipy.signal.lsim with a constant input) by kind:')
for k, v in sorted(worst.items()): print(f"  {k}: plantkit {v[0]:.1e} scipy {v[1]:.1e}")

# Stiff models: triangular, rates 10^-1 .. 10^10 (a fast mode beside slow ones), over the slow
# modes' settling: the exponential of [A B; 0 0] h squares about log2(|A| h) times.
stiff = []
for c in range(max(COUNT // 5, 1)):
    n = int(rng.integers(2, 6)); m = 1
    A0 = np.triu(rng.standard_normal((n, n)), 1) + np.diag(-10.0 ** rng.uniform(-1, 10, n))
    A0[0, 0] = -10.0 ** rng.uniform(-1, 0)
    B0 = rng.standard_normal((n, m)); C0 = rng.standard_normal((1, n))
    slow = min(abs(np.diag(A0))); stiff.append(dict(A=A0, B=B0, C=C0, D=np.zeros((1, m)), t=list(np.linspace(0, 7 / slow, 12))))
res = plantkit([dict(op='step', A=c['A'].tolist(), B=c['B'].tolist(), C=c['C'].tolist(), D=c['D'].tolist(), t=c['t']) for c in stiff])
w = [0, 0]
for c, r in zip(stiff, res):
    n = c['A'].shape[0]; Y = []
    for tk in c['t']:
        M = np.zeros((n + 1, n + 1)); M[:n, :n] = c['A'] * tk; M[:n, n:] = c['B'] * tk
        E = mp.expm(mp.matrix(M.tolist())); Y.append(float((mp.matrix(c['C'].tolist()) * E[:n, n])[0]))
    Y = np.array(Y); scale = np.abs(Y).max()
    w[0] = max(w[0], np.abs(np.array(r['X'][0])[0] - Y).max() / scale if r['ok'] else float('inf'))
    U = np.ones((len(c['t']), 1))
    try: w[1] = max(w[1], np.abs(ss.lsim((c['A'], c['B'], c['C'], c['D']), U, c['t'], interp=False)[1] - Y).max() / scale)
    except Exception: w[1] = float('inf')
print(f'step_response of {len(stiff)} stiff models (rates 1e-1 .. 1e10): plantkit {w[0]:.1e} scipy {w[1]:.1e}')
