#!/usr/bin/env python3
"""Writes the seed corpus of every harness (tests/fuzz/corpus/<harness>/), each reproducer of
issue 9 among them, in the byte format of fuzz_common.hpp's Reader. Run it after changing a
harness's input format; the files are committed."""
import os
import struct

here = os.path.dirname(os.path.abspath(__file__))


class Seed:
    """Bytes as the Reader reads them."""

    def __init__(self):
        self.b = bytearray()

    def byte(self, v):
        self.b.append(v & 0xFF)
        return self

    def raw(self, x):  # number(): tag 0, then the 8 bytes of the double
        self.b.append(0)
        self.b += struct.pack("<d", x)
        return self

    def zero(self):  # number(): tag 1
        return self.byte(1)


def write(harness, name, data):
    d = os.path.join(here, "corpus", harness)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(bytes(data))


# ---- fuzz_cli: one argument per line, the first naming the program -----------------------------
cli = {
    "dopri5_nan_step": "manipulator\nsimulate\n--x0\n1.586649487474956,-1e308\n--u\n212.7564026264265\n--t-end\n0.002719\n"
                       "--dt\n0.0013595\n--rtol\n4.9e-324\n--atol\n1e-12\n--method\ndopri5",
    "dopri5_tiny_rtol": "manipulator\nsimulate\n--x0\n1.586649487474956,-1e308\n--u\n212.7564026264265\n--t-end\n0.002719\n"
                        "--dt\n0.0013595\n--rtol\n1e-300\n--atol\n1e-12\n--method\ndopri5",
    "motor_t_end_1e308": "dc-motor\nsimulate\n--x0\n0.83,250.4,-0.84\n--t-end\n1e308\n--dt\n1e308\n--atol\n1e-12",
    "cart_long_run": "cart-pendulum\nsimulate\n--x0\n0.1,0,0,0\n--t-end\n1e6\n--dt\n1",
    "motor_dbl_max": "dc-motor\nsimulate\n--x0\n1.7976931348623157e308,1.7976931348623157e308,0\n--t-end\n1\n--method\nadams",
    "motor_u0_1e308": "dc-motor\nlinearize\n--u0\n1e308",
    "motor_u0_1e308_json": "dc-motor\nlinearize\n--u0\n1e308\n--format\njson",
    "arm_l_1e300": "manipulator\nlinearize\n--param\nl=1e300\n--x0\n0,0",
    "plus_minus": "dc-motor\nlinearize\n--u0\n+-1",
    "empty_dt": "cart-pendulum\nsimulate\n--x0\n0,0,0,0\n--t-end\n1\n--dt\n",
    "underflow": "dc-motor\nlinearize\n--u0\n1e-400",
    "subnormal_J": "dc-motor\nlinearize\n--param\nJ=1e-310",
    "subnormal_J_simulate": "dc-motor\nsimulate\n--param\nJ=1e-310\n--x0\n0,0,0\n--t-end\n1",
    "theta_bar": "manipulator\nlinearize\n--theta-bar\n0.5\n--format\njson",
    "cart_json": "cart-pendulum\nlinearize\n--format\njson",
    "help": "cart-pendulum\n--help",
    "simulate_json": "cart-pendulum\nsimulate\n--x0\n0.1,0,0,0\n--t-end\n1\n--dt\n0.1\n--format\njson",
    "bode_plot": "cart-pendulum\nbode\n--plot\nx.png\n--plot-size\n640x480",
    "nyquist_w": "dc-motor\nnyquist\n--w\n0,1,10\n--format\ncsv",
    "pzmap_discrete": "manipulator\npzmap\n--sample-time\n0.01\n--format\njson\n--plot\np.svg",
    "margin_gain": "dc-motor\nmargin\n--gain\n2\n--output\ntheta\n--plot\nm.png",
    "compare_perturb": "cart-pendulum\ncompare\n--perturb\ntheta=0.1,u=1\n--t-end\n0.5\n--plot\nc.svg",
    "step_dt": "manipulator\nstep\n--t-end\n2\n--dt\n0.1\n--plot\ns.png",
    "simulate_plot": "cart-pendulum\nsimulate\n--x0\n0.1,0,0,0\n--t-end\n1\n--plot\nsim.png",
}
for name, text in cli.items():
    write("fuzz_cli", name, text.encode())

# ---- fuzz_parse: a mode byte (0 number, 1 vector, 2 parameters), then the text -----------------
parse = {
    "plus_minus": (0, "+-1"), "empty": (0, ""), "underflow": (0, "1e-400"), "subnormal": (0, "4.9e-324"),
    "overflow": (0, "1e400"), "max": (0, "1.7976931348623157e308"), "min_normal": (0, "2.2250738585072014e-308"),
    "exp": (0, "-6.02E+23"), "dot": (0, ".5"), "trailing_dot": (0, "5."), "hex": (0, "0x1p3"), "inf": (0, "-inf"),
    "nan": (0, "nan"), "spaces": (0, "  12.5 "), "zeros": (0, "0.000e-999"),
    "vector": (1, "1,2,3"), "vector_empty": (1, "1,,3"), "vector_short": (1, "1,2"),
    "params": (2, "M=3.5\nm=0.6"), "params_bad": (2, "l=1e300\nlc=abc"), "params_unknown": (2, "q=1"),
}
for name, (mode, text) in parse.items():
    write("fuzz_parse", name, bytes([mode]) + text.encode())


# ---- fuzz_linearize: plant byte, per parameter (set?, value), x0, u0, what ---------------------
def lin(plant, nparams, params, x0, u0, what):
    s = Seed().byte(plant)
    for i in range(nparams):
        if i in params:
            s.byte(1).byte(0).raw(params[i])  # set; parameter(): byte % 4 == 0 -> number()
        else:
            s.byte(0)
    for v in x0:
        s.byte(1).raw(v)
    for v in u0:
        s.byte(1).raw(v)
    return s.byte(what).b


# DcMotor params J, b, K, R, L; CartPendulum M, m, l, g; Manipulator M, m, l, lc, B, g.
write("fuzz_linearize", "motor_u0_1e308", lin(0, 5, {}, [0, 0, 0], [1e308], 1))
write("fuzz_linearize", "motor_J_subnormal", lin(0, 5, {0: 1e-310}, [0, 0, 0], [0], 1))
write("fuzz_linearize", "motor_bJ_overflow", lin(0, 5, {0: 1e-300, 1: 1e10}, [0, 0, 0], [0], 1))
write("fuzz_linearize", "cart_M_tiny", lin(1, 4, {0: 1e-200}, [0, 0, 0, 0], [0], 1))
write("fuzz_linearize", "cart_trim", lin(1, 4, {}, [0.1, 0, 0, 0], [0], 3))
write("fuzz_linearize", "arm_l_1e300", lin(2, 6, {2: 1e300}, [0, 0], [0], 1))
write("fuzz_linearize", "arm_trim_pi4", lin(2, 6, {}, [0.7853981633974483, 0], [0], 0))
write("fuzz_linearize", "arm_trim_huge", lin(2, 6, {}, [1e300, 0], [0], 0))


# ---- fuzz_statespace: n, m, p, density (bytes), entries, D flag ---------------------------------
def ss(A, B, C, D=None):
    n, m, p = len(A), len(B[0]), len(C)
    s = Seed().byte(n - 1).byte(m - 1).byte(p - 1).byte(3)  # density 4: every entry read
    for M in (A, B, C):
        for j in range(len(M[0])):
            for i in range(len(M)):
                s.byte(0)  # integer(1, 4) = 1 <= density
                s.raw(M[i][j])
    if D is None:
        s.byte(0)
    else:
        s.byte(1)
        for j in range(len(D[0])):
            for i in range(len(D)):
                s.byte(0).raw(D[i][j])
    return s.b


J, b, K, L, R = 1e-6, 1e-6, 0.01, 1e-7, 1.0
write("fuzz_statespace", "tiny_motor", ss([[0, 1, 0], [0, -b / J, K / J], [0, -K / L, -R / L]], [[0], [0], [1 / L]],
                                          [[1, 0, 0], [0, 1, 0]]))
write("fuzz_statespace", "cart_upright", ss([[0, 1, 0, 0], [42.51, 0, 0, 0], [0, 0, 0, 1], [-2.943, 0, 0, 0]],
                                            [[0], [-3.333], [0], [1]], [[1, 0, 0, 0], [0, 0, 1, 0]]))
write("fuzz_statespace", "jordan_axis", ss([[0, 1, 0], [0, 0, 1], [0, 0, 0]], [[0], [0], [1]], [[1, 0, 0]], [[0]]))
write("fuzz_statespace", "huge", ss([[1e300, -1e300], [1e300, 1e-300]], [[1e308], [0]], [[1e-308, 1]], [[1e300]]))
write("fuzz_statespace", "spread", ss([[-1e-8, 0, 0], [0, -1, 0], [0, 0, -1e8]], [[1], [1], [1]], [[1, 1, 1]]))


# ---- fuzz_simulate (see fuzz_simulate.cpp for the order of the reads) ---------------------------
def sim(plant, nparams, nx, x0, u, t_end, outputs, method, rtol=None, atol=None, kind=0, t_switch=None, t0=None):
    s = Seed().byte(plant)
    for _ in range(nparams):
        s.byte(1)  # parameter left as default
    for v in x0:
        s.byte(1).raw(v)
    s.byte(1).raw(u)
    for _ in range(nx):  # K = 0: integer(-20, 20) with byte 20
        s.byte(0).byte(20)
    if t0 is None:
        s.byte(1)
    else:
        s.byte(0).raw(t0)
    s.byte(1).raw(t_end)
    s.byte(outputs - 1)
    s.byte(method)
    for tol in (rtol, atol):
        if tol is None:
            s.byte(0)
        else:
            s.byte(1).raw(tol)
    s.byte(1).byte(1)  # max_step, initial_step untouched
    s.byte(kind)
    if t_switch is None:
        s.zero()
    else:
        s.raw(t_switch)
    if method != 2:
        s.byte(0)  # no event
    return s.b


write("fuzz_simulate", "dopri5_nan_step", sim(2, 6, 2, [1.586649487474956, -1e308], 212.7564026264265, 0.002719, 2, 2,
                                              rtol=4.9e-324, atol=1e-12))
write("fuzz_simulate", "motor_t_end_1e308", sim(0, 5, 3, [0.83, 250.4, -0.84], 0.0, 1e308, 1, 0, atol=1e-12))
write("fuzz_simulate", "cart_long_run", sim(1, 4, 4, [0.1, 0, 0, 0], 0.0, 1e6, 50, 0))
write("fuzz_simulate", "motor_dbl_max_adams", sim(0, 5, 3, [1.7976931348623157e308] * 3, 1.0, 1.0, 3, 1))
write("fuzz_simulate", "cart_nan_input", sim(1, 4, 4, [0.1, 0, 0, 0], 0.0, 1.0, 10, 0, kind=3, t_switch=0.5))
write("fuzz_simulate", "cart_nan_input_adams", sim(1, 4, 4, [0.1, 0, 0, 0], 0.0, 1.0, 10, 1, kind=3, t_switch=0.5))
write("fuzz_simulate", "repeated_times", sim(0, 5, 3, [0, 0, 0], 1.0, 1e16 + 10, 10, 0, t0=1e16))
write("fuzz_simulate", "arm_step", sim(2, 6, 2, [0.5, 0], 5.0, 2.0, 20, 0, kind=1, t_switch=1.0))
