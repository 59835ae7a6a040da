"""h2_norm of random stable models (continuous and discrete) against sqrt(trace(C P C')) with P the
50-digit Kronecker solution: a quarter in states of units 10^-5..10^5, a quarter nearly
triangular. Prints the largest relative error per kind.
    h2.py SEED COUNT"""
import json, sys
import numpy as np
from common import kron_ref, plantkit

rng = np.random.default_rng(int(sys.argv[1])); COUNT = int(sys.argv[2])
cases = []
for c in range(COUNT):
    n = int(rng.integers(1, 7)); m = int(rng.integers(1, 3)); p = int(rng.integers(1, 3)); kind = c % 4; disc = (c // 4) % 2 == 1
    A0 = rng.standard_normal((n, n))
    if kind == 3: A0 = np.triu(A0) + 1e-6 * rng.standard_normal((n, n))
    if disc: A0 = A0 / (max(abs(np.linalg.eigvals(A0))) * rng.uniform(1.05, 2))
    else: A0 = A0 - (max(np.linalg.eigvals(A0).real) + rng.uniform(0.05, 1)) * np.eye(n)
    B0 = rng.standard_normal((n, m)); C0 = rng.standard_normal((p, n))
    t = 10.0 ** rng.uniform(-5, 5, n) if kind == 1 else np.ones(n)
    T, Ti = np.diag(t), np.diag(1 / t)
    cases.append(dict(A=T @ A0 @ Ti, B=T @ B0, C=C0 @ Ti, Ts=1.0 if disc else 0.0, A0=A0, B0=B0, C0=C0, kind=kind, disc=disc))
lines = [json.dumps(dict(op='h2', A=c['A'].tolist(), B=c['B'].tolist(), C=c['C'].tolist(), Ts=c['Ts'])) for c in cases]
outs = {'plantkit': plantkit([json.loads(l) for l in lines])}
worst = {d: {} for d in outs}
for i, c in enumerate(cases):
    P = kron_ref('dlyap' if c['disc'] else 'lyap', c['A0'], None, c['B0'] @ c['B0'].T)
    ref = np.sqrt(np.trace(c['C0'] @ P @ c['C0'].T))
    for d in outs:
        r = outs[d][i]; k = (c['kind'], c['disc'])
        e = abs(r['X'] - ref) / ref if r['ok'] else float('inf')
        worst[d][k] = max(worst[d].get(k, 0), e)
for d in outs: print(d, {f"kind{k[0]}{'d' if k[1] else 'c'}": f"{v:.1e}" for k, v in sorted(worst[d].items())})
