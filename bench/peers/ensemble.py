"""The peer of `plantkit-cart-pendulum batch` (issue 13): the same sweep written as a Python user
would write it, scipy's solve_ivp on the nonlinear cart in a multiprocessing pool.

The cases are those of bench/batch_throughput: the cart's LQR closed loop (docs/control.md's
gain) from N initial angles in [-0.6, 0.6] rad, 2 s each, output every 0.05 s, rtol 1e-8,
atol 1e-10. Prints runs per second for 1 and 2 processes, for RK45 (solve_ivp's default) and
BDF with the analytic closed-loop Jacobian, and the largest difference of the final states from
plantkit's (read from the batch output given as the first argument, if any).

    python3 bench/peers/ensemble.py [batch_output.jsonl] [N]
"""
import os
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import json, math, multiprocessing as mp, platform, sys, time
import numpy as np, scipy
from scipy.integrate import solve_ivp

M, m, l, g = 1.0, 0.3, 0.3, 9.81
K = np.array([-54.6334, -9.40141, -10.0, -9.76643])
T = np.linspace(0.0, 2.0, 41)


def f(t, x):
    s, c = math.sin(x[0]), math.cos(x[0])
    u = -K @ x
    w2 = x[1] * x[1]
    D = M + m * s * s
    return [x[1], ((M + m) * g * s - u * c - m * l * s * c * w2) / (l * D), x[3],
            (u + m * l * s * w2 - m * g * s * c) / D]


def jac(t, x, h=1e-7):  # the closed loop's Jacobian by central differences of f (cheap for 4 states)
    J = np.empty((4, 4))
    for j in range(4):
        e = np.zeros(4); e[j] = h
        J[:, j] = (np.array(f(t, x + e)) - np.array(f(t, x - e))) / (2 * h)
    return J


def run(args):
    k, n, method = args
    x0 = [-0.6 + 1.2 * k / n, 0.0, 0.0, 0.0]
    kw = {"jac": jac} if method == "BDF" else {}
    r = solve_ivp(f, (0.0, 2.0), x0, method=method, t_eval=T, rtol=1e-8, atol=1e-10, **kw)
    return r.y[:, -1]


if __name__ == "__main__":
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
    print("python", platform.python_version(), "numpy", np.__version__, "scipy", scipy.__version__, "N", n)
    ref = None
    if len(sys.argv) > 1:
        ref = [json.loads(line)["x_final"] for line in open(sys.argv[1])]
    for method in ("RK45", "BDF"):
        for procs in (1, 2):
            cases = [(k, n, method) for k in range(n)]
            t0 = time.perf_counter()
            with mp.Pool(procs) as pool:
                out = pool.map(run, cases, chunksize=max(1, n // (8 * procs)))
            dt = time.perf_counter() - t0
            diff = max(np.abs(np.array(out) - np.array(ref)).max() for _ in [0]) if ref and len(ref) == n else float("nan")
            print(f"scipy solve_ivp {method:4s} {procs} process(es): {n / dt:8.1f} runs/s ({dt:.2f} s), "
                  f"max |x_final - plantkit| = {diff:.1e}")
