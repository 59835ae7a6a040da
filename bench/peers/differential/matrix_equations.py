"""lyap, dlyap, sylvester and lyap_cholesky on random equations against their 50-digit Kronecker
solutions, beside scipy: order 1 to 6; a quarter with the states in units 10^-5..10^5, a quarter
with time scaled by 10^+-4, a quarter nearly triangular. The error is |X - X_ref|_F / |X_ref|_F in
the units the problem was built in.
    matrix_equations.py SEED COUNT [OPS]     OPS: lyap,dlyap,sylvester,lyapchol (the default)"""
import json, sys
import numpy as np, scipy.linalg as sl
from common import kron_ref, plantkit

rng = np.random.default_rng(int(sys.argv[1]))
COUNT = int(sys.argv[2])
ops = (sys.argv[3] if len(sys.argv) > 3 else 'lyap,dlyap,sylvester,lyapchol').split(',')
def scale_vec(n, bad):
    return 10.0 ** rng.uniform(-5, 5, n) if bad else np.ones(n)
cases = []
for c in range(COUNT):
    op = ops[c % len(ops)]
    n = int(rng.integers(1, 7)); kind = c // len(ops) % 4
    bad = kind == 1; tscale = 10.0 ** rng.uniform(-4, 4) if kind == 2 else 1.0
    A0 = rng.standard_normal((n, n))
    if kind == 3:  # graded / nearly defective
        A0 = np.triu(A0) + 1e-6 * rng.standard_normal((n, n))
    if op in ('lyap', 'lyapchol'):
        A0 = A0 - (max(np.linalg.eigvals(A0).real) + rng.uniform(0.05, 1)) * np.eye(n)
    if op == 'dlyap':
        A0 = A0 / (max(abs(np.linalg.eigvals(A0))) * rng.uniform(1.05, 2))
    t = scale_vec(n, bad); T = np.diag(t); Ti = np.diag(1 / t)
    if op == 'sylvester':
        m = int(rng.integers(1, 6)); B0 = rng.standard_normal((m, m)); C0 = rng.standard_normal((n, m))
        s = scale_vec(m, bad)
        A = T @ A0 @ Ti * tscale; B = np.diag(1/s) @ B0 @ np.diag(s) * tscale; C = T @ C0 @ np.diag(s) * tscale
        cases.append(dict(op=op, A=A, B=B, C=C, Ta=t, Tb=s, kind=kind))
    elif op == 'lyapchol':
        m = int(rng.integers(1, 4)); B0 = rng.standard_normal((n, m))
        A = T @ A0 @ Ti * tscale; B = T @ B0 * np.sqrt(tscale)
        cases.append(dict(op=op, A=A, B=B, C=B @ B.T, Ta=t, Tb=t, kind=kind))
    else:
        G = rng.standard_normal((n, n)); Q0 = G @ G.T
        ts = tscale if op == 'lyap' else 1.0
        A = T @ A0 @ Ti * ts; Q = T @ Q0 @ T * ts
        cases.append(dict(op=op, A=A, B=None, C=(Q + Q.T) / 2, Ta=t, Tb=t, kind=kind))
lines = []
for cs in cases:
    d = dict(op=cs['op'], A=cs['A'].tolist())
    if cs['op'] == 'sylvester': d.update(B=cs['B'].tolist(), C=cs['C'].tolist())
    elif cs['op'] == 'lyapchol': d.update(B=cs['B'].tolist())
    else: d.update(Q=cs['C'].tolist())
    lines.append(json.dumps(d))
res = plantkit([json.loads(l) for l in lines])
stats = {}
for cs, line in zip(cases, res):
    op = cs['op']; r = line; st = stats.setdefault(op, dict(n=0, pk_fail=0, sp_fail=0, pk_bad=[], sp_bad=[]))
    st['n'] += 1
    refop = 'lyap' if op == 'lyapchol' else op
    try:
        Xr = kron_ref(refop, cs['A'], cs['B'], cs['C'] if op != 'lyapchol' else cs['C'])
    except Exception as e:
        continue
    Da, Db = np.diag(1 / cs['Ta']), np.diag(1 / cs['Tb'])
    def err(X):
        if op == 'lyapchol': X = X @ X.T
        nat = Da @ (X - Xr) @ Db; ref = Da @ Xr @ Db
        return np.linalg.norm(nat) / max(np.linalg.norm(ref), 1e-300), np.linalg.norm(X - Xr) / max(np.linalg.norm(Xr), 1e-300)
    if r['ok']:
        e = err(np.array(r['X'], dtype=float).reshape(Xr.shape if op != 'lyapchol' else (len(Xr), -1)))
        st['pk_bad'].append(e)
    else:
        st['pk_fail'] += 1; st.setdefault('pk_err', []).append(r['error'][:100])
    try:
        A = cs['A']
        if op == 'lyap': Xs = sl.solve_continuous_lyapunov(A, -cs['C'])
        elif op == 'dlyap': Xs = sl.solve_discrete_lyapunov(A, cs['C'])
        elif op == 'sylvester': Xs = sl.solve_sylvester(A, cs['B'], cs['C'])
        elif op == 'lyapchol': Xs = np.linalg.cholesky(sl.solve_continuous_lyapunov(A, -cs['C']) + 0j).real
        if not np.all(np.isfinite(Xs)): raise ValueError('nonfinite')
        st['sp_bad'].append(err(Xs))
    except Exception as e:
        st['sp_fail'] += 1
for op, st in stats.items():
    pk = np.array(st['pk_bad']) if st['pk_bad'] else np.zeros((1, 2)); sp = np.array(st['sp_bad']) if st['sp_bad'] else np.zeros((1, 2))
    print(f"{op}: {st['n']} cases; plantkit fails {st['pk_fail']}, scipy fails {st['sp_fail']}")
    for name, a in (('plantkit', pk), ('scipy', sp)):
        print(f"  {name:8s} natural-units err: median {np.median(a[:,0]):.2e} max {a[:,0].max():.2e} (>1e-6: {(a[:,0]>1e-6).sum()}) | normwise max {a[:,1].max():.2e} (>1e-6: {(a[:,1]>1e-6).sum()})")
    if st.get('pk_err'): print('  plantkit errors:', sorted(set(st['pk_err']))[:5])
