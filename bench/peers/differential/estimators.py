"""lqe and dlqe (Kalman gains) on random detectable models against 50-digit references (Newton's
method on the Riccati equation, Kleinman or Hewer, in mpmath, from scipy's solution of the
well-scaled problem), beside scipy's solve_continuous_are / solve_discrete_are. Order 1 to 5, with
cross covariance in half the cases; a third in states of units 10^-5..10^5, a third with the noise
and the measurements in units 10^-5..10^5. Errors of L and P in the units the problem was built in.
    estimators.py SEED COUNT"""
import json, sys
import numpy as np, mpmath as mp, scipy.linalg as sl
from common import plantkit

mp.mp.dps = 50
rng = np.random.default_rng(int(sys.argv[1])); COUNT = int(sys.argv[2])


def mpm(M): return mp.matrix(np.asarray(M, dtype=float).tolist())


def kron_solve(F, Q, disc):
    """X with F X + X F' + Q = 0 (continuous) or X = F X F' + Q (discrete), in mp."""
    n = F.rows; M = mp.matrix(n * n, n * n); rhs = mp.matrix(n * n, 1)
    for j in range(n):
        for i in range(n):
            r = i + j * n; rhs[r] = -Q[i, j]
            if disc: M[r, r] -= 1
            for k in range(n):
                if disc:
                    for l in range(n): M[r, k + l * n] += F[i, k] * F[j, l]
                else:
                    M[r, k + j * n] += F[i, k]; M[r, i + k * n] += F[j, k]
    x = mp.lu_solve(M, rhs); X = mp.matrix(n, n)
    for j in range(n):
        for i in range(n): X[i, j] = x[i + j * n]
    return X


def reference(A, C, Q, R, S, P0, disc):
    """The stabilising solution and gain by Newton's method from P0 (stabilising)."""
    A, C, Q, R, S, P = mpm(A), mpm(C), mpm(Q), mpm(R), mpm(S), mpm(P0)
    Ri = R ** -1
    for it in range(30):
        L = (A * P * C.T + S) * (C * P * C.T + R) ** -1 if disc else (P * C.T + S) * Ri
        F = A - L * C
        Pn = kron_solve(F, (L * R * L.T - L * S.T - S * L.T + Q) * (-1 if disc else 1), disc)
        if disc: Pn = -Pn  # kron_solve's discrete form solves X = F X F' - Q'
        d = mp.mnorm(Pn - P, 'f') / mp.mnorm(Pn, 'f'); P = (Pn + Pn.T) / 2
        if d < mp.mpf(10) ** -40: break
    L = (A * P * C.T + S) * (C * P * C.T + R) ** -1 if disc else (P * C.T + S) * Ri
    ev = np.linalg.eigvals(np.array((A - L * C).tolist(), dtype=float))
    ok = max(abs(ev)) < 1 if disc else max(ev.real) < 0
    return np.array(L.tolist(), dtype=float), np.array(P.tolist(), dtype=float), ok


def scipy_gain(A, C, G, Qn, Rn, Nn, disc):
    Q = G @ Qn @ G.T; S = G @ Nn
    if disc:
        P = sl.solve_discrete_are(A.T, C.T, Q, Rn, s=S)
        return np.linalg.solve((C @ P @ C.T + Rn).T, (A @ P @ C.T + S).T).T, P
    P = sl.solve_continuous_are(A.T, C.T, Q, Rn, s=S)
    return np.linalg.solve(Rn.T, (P @ C.T + S).T).T, P


cases = []
for c in range(COUNT):
    n = int(rng.integers(1, 6)); p = int(rng.integers(1, 3)); g = int(rng.integers(1, 3)); kind = c % 3; disc = (c // 3) % 2 == 1
    A0 = rng.standard_normal((n, n)); C0 = rng.standard_normal((p, n)); G0 = rng.standard_normal((n, g))
    if disc: A0 = A0 * rng.uniform(0.5, 1.5) / max(abs(np.linalg.eigvals(A0)))
    W = rng.standard_normal((g, g)); Qn0 = W @ W.T + 0.1 * np.eye(g)
    V = rng.standard_normal((p, p)); Rn0 = V @ V.T + 0.1 * np.eye(p)
    Nn0 = np.zeros((g, p))
    if (c // 6) % 2 == 1:  # cross covariance, kept inside [Qn Nn; Nn' Rn] >= 0
        Nn0 = 0.5 * sl.sqrtm(Qn0).real @ rng.uniform(-1, 1, (g, p)) / np.sqrt(g * p) @ sl.sqrtm(Rn0).real
    t = 10.0 ** rng.uniform(-5, 5, n) if kind == 1 else np.ones(n)
    w = 10.0 ** rng.uniform(-5, 5, g) if kind == 2 else np.ones(g)
    s = 10.0 ** rng.uniform(-5, 5, p) if kind == 2 else np.ones(p)
    T, Ti, Wd, Sd = np.diag(t), np.diag(1 / t), np.diag(w), np.diag(s)
    # x = T x0, w = W w0, y = S y0: the same estimator in other units.
    cases.append(dict(A=T @ A0 @ Ti, C=Sd @ C0 @ Ti, G=T @ G0 @ np.diag(1 / w), Qn=Wd @ Qn0 @ Wd, Rn=Sd @ Rn0 @ Sd,
                      Nn=Wd @ Nn0 @ Sd, disc=disc, kind=kind, t=t, s=s,
                      base=(A0, C0, G0 @ Qn0 @ G0.T, Rn0, G0 @ Nn0), base_noise=(G0, Qn0, Rn0, Nn0)))
res = plantkit([dict(op='dlqe' if c['disc'] else 'lqe', **{k: c[k].tolist() for k in ('A', 'C', 'G', 'Qn', 'Rn', 'Nn')}) for c in cases])
worst = {}; refused = {}; bad_ref = 0
for c, r in zip(cases, res):
    A0, C0, Q0, R0, S0 = c['base']
    try:
        L0s, P0s = scipy_gain(A0, C0, *c['base_noise'], c['disc'])
        Lref, Pref, ok = reference(A0, C0, Q0, R0, S0, P0s, c['disc'])
    except Exception:
        ok = False
    if not ok: bad_ref += 1; continue
    T, Ti, Si = np.diag(c['t']), np.diag(1 / c['t']), np.diag(1 / c['s'])
    def err(L, P):  # back to the units the problem was built in: L0 = T^-1 L S, P0 = T^-1 P T^-1
        return max(np.linalg.norm(Ti @ L @ np.diag(c['s']) - Lref) / np.linalg.norm(Lref),
                   np.linalg.norm(Ti @ P @ Ti - Pref) / np.linalg.norm(Pref))
    key = ('d' if c['disc'] else 'c') + str(c['kind'])
    try: e_sp = err(*scipy_gain(c['A'], c['C'], c['G'], c['Qn'], c['Rn'], c['Nn'], c['disc']))
    except Exception: e_sp = float('inf')
    e_pk = err(np.array(r['X']), np.array(r['P'])) if r['ok'] else float('inf')
    if not r['ok']: refused[key] = refused.get(key, 0) + 1; print('REFUSED', key, r['error'][:200])
    wk = worst.setdefault(key, [0, 0]); wk[0] = max(wk[0], e_pk); wk[1] = max(wk[1], e_sp)
print('largest relative error of L and P (plantkit, scipy) by kind (c/d: continuous/discrete; 0 plain, 1 state units, 2 noise and output units):')
for k, v in sorted(worst.items()): print(f"  {k}: plantkit {v[0]:.1e} scipy {v[1]:.1e} refused {refused.get(k, 0)}")
print('no reference (base problem not solvable):', bad_ref)
