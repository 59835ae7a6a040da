"""place on random controllable pairs against the poles asked for (the eigenvalues of A - B K in
40 digits), beside scipy's place_poles: order 1 to 6, 1 to 3 inputs; a third in states of units
10^-5..10^5, a third with time scaled by 10^+-3.
    place.py SEED COUNT"""
import json, sys
import numpy as np, mpmath as mp, scipy.signal as ss
from common import plantkit

mp.mp.dps = 40
rng = np.random.default_rng(int(sys.argv[1])); COUNT = int(sys.argv[2])
cases = []
for c in range(COUNT):
    n = int(rng.integers(1, 7)); m = int(rng.integers(1, min(n, 3) + 1)); kind = c % 3
    A0 = rng.standard_normal((n, n)); B0 = rng.standard_normal((n, m))
    t = 10.0 ** rng.uniform(-5, 5, n) if kind == 1 else np.ones(n)
    ts = 10.0 ** rng.uniform(-3, 3) if kind == 2 else 1.0
    A = np.diag(t) @ A0 @ np.diag(1 / t) * ts; B = np.diag(t) @ B0 * ts
    poles = []
    while len(poles) < n:
        if n - len(poles) >= 2 and rng.random() < 0.4:
            re, im = -rng.uniform(0.5, 3) * ts, rng.uniform(0.2, 2) * ts; poles += [complex(re, im), complex(re, -im)]
        else:
            poles.append(complex(-rng.uniform(0.5, 4) * ts, 0))
    cases.append(dict(A=A, B=B, poles=poles, t=t, ts=ts, kind=kind))
lines = [json.dumps(dict(op='place', A=c['A'].tolist(), B=c['B'].tolist(), poles=[[p.real, p.imag] for p in c['poles']])) for c in cases]
res = plantkit([json.loads(l) for l in lines])
def err_of(A, B, K, poles):
    M = mp.matrix((A - B @ K).tolist())
    ev = mp.eig(M, left=False, right=False)
    ev = [complex(e) for e in ev]
    req = list(poles); worst = 0
    for e in ev:
        j = min(range(len(req)), key=lambda k: abs(req[k] - e)); worst = max(worst, abs(req[j] - e) / max(abs(p) for p in poles)); req.pop(j)
    return worst
stats = {k: dict(pk=[], sp=[], pkf=0, spf=0) for k in range(3)}
for c, line in zip(cases, res):
    r = line; st = stats[c['kind']]
    if r['ok']: st['pk'].append(err_of(c['A'], c['B'], np.array(r['X']), c['poles']))
    else: st['pkf'] += 1; st.setdefault('err', []).append(r['error'][:120])
    try:
        K = ss.place_poles(c['A'], c['B'], np.array(c['poles'])).gain_matrix
        st['sp'].append(err_of(c['A'], c['B'], K, c['poles']))
    except Exception as e:
        st['spf'] += 1
for k, st in stats.items():
    pk = np.array(st['pk'] or [0]); sp = np.array(st['sp'] or [0])
    print(f"kind {k}: plantkit refused {st['pkf']}, err median {np.median(pk):.1e} max {pk.max():.1e} (>1e-6: {(pk>1e-6).sum()}); scipy failed {st['spf']}, median {np.median(sp):.1e} max {sp.max():.1e} (>1e-6: {(sp>1e-6).sum()})")
    for e in sorted(set(st.get('err', [])))[:6]: print('   ', e)
