"""Time python-control lqr/place and scipy equivalents on a 4x4 cart-pendulum."""
import os
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # threaded BLAS only adds noise for 4x4
import sys, timeit, statistics, platform
import numpy as np, scipy, scipy.linalg, scipy.signal
import control

A = np.array([[0, 1, 0, 0], [0, -0.1, -1.1772, 0.0], [0, 0, 0, 1], [0, 0.1, 25.8984, 0]], float)
B = np.array([[0], [1], [0], [-1]], float)
Q = np.diag([10.0, 1.0, 10.0, 1.0])
R = np.array([[0.1]])
poles = np.array([-2, -3, -1 + 2j, -1 - 2j])

print("python", platform.python_version(), "numpy", np.__version__, "scipy", scipy.__version__,
      "control", control.__version__)
np.set_printoptions(precision=17, floatmode="maxprec", linewidth=200)

N, REP = 200, 7
def bench(name, f):
    f()  # warm-up
    t = timeit.repeat(f, number=N, repeat=REP)
    per = [x / N * 1e6 for x in t]
    print(f"{name:32s} median {statistics.median(per):9.2f} us/call  (min {min(per):.2f}, max {max(per):.2f})")

bench("control.lqr", lambda: control.lqr(A, B, Q, R))
bench("control.place", lambda: control.place(A, B, poles))
bench("scipy solve_continuous_are", lambda: scipy.linalg.solve_continuous_are(A, B, Q, R))
bench("scipy.signal.place_poles", lambda: scipy.signal.place_poles(A, B, poles))

K, S, E = control.lqr(A, B, Q, R)
fmt = lambda M: "\n".join("  " + " ".join(f"{v:.17g}" for v in row) for row in np.atleast_2d(M))
print("lqr K =\n" + fmt(K)); print("lqr S =\n" + fmt(S)); print("lqr E =", E)
Kp = control.place(A, B, poles)
print("place K =\n" + fmt(Kp))
Kpp = scipy.signal.place_poles(A, B, poles).gain_matrix
print("scipy place_poles K =\n" + fmt(Kpp))
print("eig(A-B*Kp) =", np.linalg.eigvals(A - B @ Kp))
P = scipy.linalg.solve_continuous_are(A, B, Q, R)
print("max|S - scipy CARE| =", np.abs(S - P).max())
try:
    import slycot; print("slycot", slycot.__version__)
except ImportError:
    print("slycot not installed (control uses scipy backend)")

# c2d of the cart at 10 ms (issue 11): python-control's sample_system and scipy's cont2discrete.
sys_c = control.ss(A, B, np.eye(4)[[0, 2]], np.zeros((2, 1)))
bench("control.sample_system zoh", lambda: control.sample_system(sys_c, 0.01, method="zoh"))
bench("control.sample_system tustin", lambda: control.sample_system(sys_c, 0.01, method="tustin"))
bench("scipy cont2discrete zoh", lambda: scipy.signal.cont2discrete((A, B, np.eye(4)[[0, 2]], np.zeros((2, 1))), 0.01, method="zoh"))
