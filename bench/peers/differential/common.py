"""What the differential checks share: plantkit's answers through the driver (driver.cpp, one JSON
object per line in and out; its path in $DRIVER) and the Kronecker-product solutions of the
Sylvester, Lyapunov and Stein equations in 50 digits (mpmath), the references."""
import json, os, subprocess
import numpy as np, mpmath as mp

mp.mp.dps = 50


def plantkit(requests):
    """plantkit's answer to each request (a dict with "op" and the matrices as lists)."""
    driver = os.environ.get("DRIVER", os.path.join(os.path.dirname(__file__), "driver"))
    out = subprocess.run([driver], input="\n".join(json.dumps(r) for r in requests) + "\n",
                         capture_output=True, text=True, check=True).stdout.splitlines()
    return [json.loads(line) for line in out]


def kron_ref(op, A, B, C):
    if op == 'lyap':
        n = A.shape[0]; I = np.eye(n)
        # exact arithmetic Kronecker in mp
        M = mp.matrix(n*n, n*n); rhs = mp.matrix(n*n, 1)
        Am = mp.matrix(A.tolist())
        for j in range(n):
            for i in range(n):
                r = i + j*n
                rhs[r] = -mp.mpf(C[i, j])
                for k in range(n):
                    M[r, k + j*n] += Am[i, k]   # A X: A(i,k) X(k,j)
                    M[r, i + k*n] += Am[j, k]   # X A': X(i,k) A(j,k)
        X = mp.lu_solve(M, rhs)
        return np.array([[float(X[i + j*n]) for j in range(n)] for i in range(n)])
    if op == 'dlyap':
        n = A.shape[0]; Am = mp.matrix(A.tolist())
        M = mp.matrix(n*n, n*n); rhs = mp.matrix(n*n, 1)
        for j in range(n):
            for i in range(n):
                r = i + j*n
                rhs[r] = -mp.mpf(C[i, j])
                M[r, r] -= 1
                for k in range(n):
                    for l in range(n):
                        M[r, k + l*n] += Am[i, k] * Am[j, l]
        X = mp.lu_solve(M, rhs)
        return np.array([[float(X[i + j*n]) for j in range(n)] for i in range(n)])
    if op == 'sylvester':
        m = A.shape[0]; n = B.shape[0]; Am = mp.matrix(A.tolist()); Bm = mp.matrix(B.tolist())
        M = mp.matrix(m*n, m*n); rhs = mp.matrix(m*n, 1)
        for j in range(n):
            for i in range(m):
                r = i + j*m
                rhs[r] = mp.mpf(C[i, j])
                for k in range(m): M[r, k + j*m] += Am[i, k]
                for k in range(n): M[r, i + k*m] += Bm[k, j]
        X = mp.lu_solve(M, rhs)
        return np.array([[float(X[i + j*m]) for j in range(n)] for i in range(m)])
