"""The structure verdicts and minimal orders where rounding decides them (not in CI; see run).

Four families built from a known Kalman decomposition, then hidden by a random orthogonal (or
general) similarity and, for half of them, state units 10^k, k in [-3, 3]:
1. a minimal part with one weakly coupled mode (1e-4 .. 1e-2) beside a hidden mode at 0, 1e-9
   or 1e-5 (z = 0, 1e-7 or 1): the order of transfer_function must be the minimal part's;
2. a controllable part of 3 states beside an uncontrollable integrator and mode -1: never
   stabilizable, the controllable order 3;
3. G = c b / s realised with 1 or 2 unobservable states (exact entries): no DC gain;
4. a Jordan block at 0 of a reached, unobserved mode and an unreached, observed one that drives
   it, beside 1 or 2 reached and observed modes, in a general basis (units 10^k for half): both
   orders are one less than the states.
Prints the number of wrong answers of each. With seed 1 and 400 of each: 1, 0, 0 and 0 (before the
staircase's check of weak steps and the fixes beside it: 116, 2, 39 and 67; before its Newton
steps, 1, 0, 0 and 72).
usage: structure.py SEED COUNT"""
import sys
import numpy as np
from common import plantkit

rng = np.random.default_rng(int(sys.argv[1]))
COUNT = int(sys.argv[2])


def units(A, B, C):
    t = 10.0 ** rng.integers(-3, 4, A.shape[0]).astype(float)
    return (t[:, None] * A) / t[None, :], t[:, None] * B, C / t[None, :]


def req(op, A, B, C, Ts=0.0):
    return dict(op=op, A=A.tolist(), B=B.tolist(), C=C.tolist(), D=[[0.0]], Ts=Ts)


# 1. weakly coupled mode beside a hidden one near the boundary
cases = []
for c in range(COUNT):
    disc = c % 2 == 1
    n1 = int(rng.integers(2, 5)); nh = int(rng.integers(1, 3))
    ev = -rng.uniform(0.2, 3, n1) if not disc else rng.uniform(-0.9, 0.9, n1)
    b = rng.standard_normal((n1, 1)); cc = rng.standard_normal((1, n1))
    weak = 10.0 ** rng.uniform(-4, -2)
    if rng.uniform() < 0.5: cc[0, 0] *= weak
    else: b[0, 0] *= weak
    hv = float(rng.choice([0.0, 1e-9, 1e-5])) if not disc else float(rng.choice([0.0, 1e-7, 1.0]))
    n = n1 + nh; A = np.zeros((n, n)); A[:n1, :n1] = np.diag(ev)
    A[n1:, n1:] = np.diag([hv] * nh) + np.diag(np.ones(nh - 1), 1) * (rng.uniform() < 0.5)
    B = np.zeros((n, 1)); C = np.zeros((1, n)); B[:n1] = b; C[:, :n1] = cc
    if rng.uniform() < 0.5: A[n1:, :n1] = rng.standard_normal((nh, n1)); B[n1:] = rng.standard_normal((nh, 1))  # unobservable
    else: A[:n1, n1:] = rng.standard_normal((n1, nh)); C[:, n1:] = rng.standard_normal((1, nh))  # uncontrollable
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    A, B, C = Q @ A @ Q.T, Q @ B, C @ Q.T
    if c % 4 >= 2: A, B, C = units(A, B, C)
    cases.append((n1, req('tfall', A, B, C, 1.0 if disc else 0.0)))
res = plantkit([r for _, r in cases])
high = sum(1 for (n1, _), r in zip(cases, res) if r['ok'] and len(r['X'][0]['poles']) > n1)
low = sum(1 for (n1, _), r in zip(cases, res) if r['ok'] and len(r['X'][0]['poles']) < n1)
print(f"weak coupling beside a hidden mode: {len(cases)} models, order too high {high}, too low {low}, "
      f"refused {sum(not r['ok'] for r in res)}")

# 2. an uncontrollable integrator behind a controllable part
reqs = []
for k in range(COUNT):
    A0 = np.zeros((5, 5)); A0[:3, :3] = rng.standard_normal((3, 3)) - 2 * np.eye(3)
    A0[:3, 3:] = rng.standard_normal((3, 2)); A0[4, 4] = -1.0; A0[4, 3] = rng.standard_normal()
    B0 = np.zeros((5, 1)); B0[:3, 0] = rng.standard_normal(3)
    C0 = rng.standard_normal((1, 5))
    if k % 2: T = rng.standard_normal((5, 5)) + 2 * np.eye(5); Ti = np.linalg.inv(T)
    else: T, _ = np.linalg.qr(rng.standard_normal((5, 5))); Ti = T.T
    A, B, C = T @ A0 @ Ti, T @ B0, C0 @ Ti
    if k % 4 >= 2: A, B, C = units(A, B, C)
    reqs.append(req('struct', A, B, C))
res = plantkit(reqs)
wrong = sum(1 for r in res if r['stabz']['holds'] or r['ctrb']['order'] != 3)
print(f"an uncontrollable integrator: {len(res)} models, wrong stabilizable verdict or order {wrong}")

# 3. an integrator behind unobservable states, exact entries
reqs = []
for k in range(COUNT):
    n2 = int(rng.integers(1, 3)); Ah = np.zeros((n2, n2))
    if n2 == 2 and rng.uniform() < 0.5: Ah[0, 1] = 1.0
    if rng.uniform() < 0.5: Ah[-1, -1] = -rng.uniform(0.1, 3)
    n = 1 + n2; A = np.zeros((n, n)); A[1:, 1:] = Ah; A[1:, 0] = np.round(rng.standard_normal(n2), 3)
    B = np.round(rng.standard_normal((n, 1)), 3); C = np.zeros((1, n)); C[0, 0] = np.round(rng.standard_normal(), 3)
    reqs.append(req('tfall', A, B, C))
res = plantkit(reqs)
finite = sum(1 for r in res if not r['ok'] or r['X'][0]['dc'] is not None or len(r['X'][0]['poles']) != 1)
print(f"G = c b / s behind unobservable states: {len(res)} models, a DC gain or a wrong order {finite}")

# 4. a hidden mode of a Jordan block: x2 (reached, unobserved, 0) driven by x3 (observed, unreached, 0)
reqs, orders = [], []
for k in range(COUNT):
    n1 = int(rng.integers(1, 3)); n = n1 + 2; m = int(rng.integers(1, 3))
    A0 = np.zeros((n, n)); A0[:n1, :n1] = np.diag(-rng.uniform(0.5, 3, n1))
    A0[:n1, n - 1] = rng.standard_normal(n1)                                  # observed part, driven by x3
    A0[n1, :n1] = rng.standard_normal(n1); A0[n1, n - 1] = rng.choice([-1, 1]) * rng.uniform(0.3, 1)  # x2
    B0 = np.zeros((n, m)); B0[:n1 + 1] = rng.standard_normal((n1 + 1, m))
    C0 = np.zeros((1, n)); C0[0, :n1] = rng.standard_normal(n1); C0[0, n - 1] = rng.standard_normal()
    T = rng.standard_normal((n, n))
    if k % 2: T = (10.0 ** rng.uniform(-3, 3, n))[:, None] * T
    Ti = np.linalg.inv(T)
    reqs.append(dict(op='struct', A=(Ti @ A0 @ T).tolist(), B=(Ti @ B0).tolist(), C=(C0 @ T).tolist(), D=np.zeros((1, m)).tolist(), Ts=0.0))
    orders.append(n - 1)
res = plantkit(reqs)
wrong = sum(1 for r, o in zip(res, orders) if not r['ok'] or r['obsv']['order'] != o or r['ctrb']['order'] != o)
print(f"a hidden mode of a Jordan block: {len(res)} models, a wrong order {wrong}")
