"""sin, cos and atan2 written out in SX arithmetic, and the pass that puts them in place of libm's.

Why: in hic_tau the 7 sincos and 4 atan2 calls were ~1400 of ~6100 x86 instructions per call (callgrind),
and each call spills every live xmm register (all are caller-saved). Written out, they are ~65 SX
operations per angle that the compiler schedules with the rest of the law, and the generated code's
results no longer depend on the libm it is linked with.

The kernels are fdlibm's (Sun's freely distributable libm, the base of most C libraries):
__kernel_sin / __kernel_cos on |r| <= pi/4 and the atan polynomial on |t| <= 7/16, with a
Cody-Waite reduction by pi/2 in three parts. Accuracy, measured against long-double libm
(tests/test_elementary.py): sin and cos within 1.5 ulp for |x| <= 4 and 2.5 ulp for |x| <= 1e6,
atan2 within 2.5 ulp (libm: 0.5 ulp); in the law this is ~1e-16 relative, far below its conditioning.

Semantics at the edges (tested):
- sin, cos: for |x| >= X_MAX (1e6 rad) the argument is taken as 0 (sin 0, cos 1): a joint angle that large
  is a fault the runtime reports (JOINT_LIMIT: no robot's limits may reach 1e5 rad, hicgen.robot), and the
  reduction would no longer be exact. The law's torque there is finite but computed at q = 0 for that joint
  (the runtime brakes). NaN and +-inf give NaN, like libm. sin(-0) is +0 (libm: -0).
- atan2(y, x): any finite arguments as libm, except the signs of zero: atan2(+-0, x) is +0 for x >= 0
  (including x = -0) and +pi for x < 0. NaN in, NaN out; an infinite argument gives NaN (the law's
  arguments are entries of rotation matrices).
No data-dependent branch: the quadrant of sin/cos is computed from k by exact arithmetic (k rounded with
the 1.5 * 2^52 shift, no floor, no comparison), and atan2's octant is selected by exact arithmetic blends, so
the time does not depend on where the angle is (a select compiles to a branch, which a changing octant
mispredicts).

The sin and cos of a joint input are not computed in the law's scalar code at all: `lower(f, hoist=True)`
returns the law with them as extra inputs, and the generated C computes them first, four lanes at a time,
with the same operations in the same order as `sincos(flush_tiny(x))` here (hicgen/codegen/vtrig.py): the
C and the law's .casadi graph agree bit for bit (tests/test_vtrig.py).
"""

from __future__ import annotations

import casadi as ca

X_MAX = 1.0e6  # |x| beyond this: the argument of sin/cos is taken as 0 (the reduction is exact below it)
TINY = 1.0e-60  # joint positions and velocities below this in magnitude are taken as 0 (flush_tiny)

# pi/2 in three parts: P1 and P2 have 33 significant bits, so k*P1 and k*P2 are exact for |k| < 2^20
# (|x| < 1.6e6); P2T is the tail. fdlibm's pio2_1, pio2_2, pio2_2t.
_INV_PIO2 = 6.36619772367581382433e-01
_P1 = 1.57079632673412561417e+00
_P2 = 6.07710050630396597660e-11
_P2T = 2.02226624879595063154e-21
# __kernel_sin, __kernel_cos (|r| <= pi/4)
_S = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
      2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
_C = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
      -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)
# atan on |t| <= 7/16 (fdlibm's aT)
_AT = (3.33333333333329318027e-01, -1.99999999998764832476e-01, 1.42857142725034663711e-01,
       -1.11111104054623557880e-01, 9.09088713343650656196e-02, -7.69187620504482999495e-02,
       6.66107313738753120669e-02, -5.83357013379057348645e-02, 4.97687799461593236017e-02,
       -3.65315727442169155270e-02, 1.62858201153657823623e-02)
_PIO4_HI, _PIO4_LO = 7.85398163397448278999e-01, 3.06161699786838301793e-17
_PIO2_HI, _PIO2_LO = 1.57079632679489655800e+00, 6.12323399573676603587e-17
_PI_HI, _PI_LO = 3.14159265358979311600e+00, 1.22464679914735317720e-16


def _horner(z, coeffs):
    acc = coeffs[-1]
    for c in reversed(coeffs[:-1]):
        acc = c + z * acc
    return acc


ROUND_SHIFT = 6755399441055744.0  # 1.5 * 2^52


def _round(t):
    """t rounded to the nearest integer (ties to even), for |t| < 2^51: t + 1.5 * 2^52 lands where the doubles
    are the integers, and taking the shift away again is exact. No floor (a libm call without SSE4.1) and no
    comparison. Written `+ (-shift)`: casadi folds `(t + c) - c` back into t."""
    return (t + ROUND_SHIFT) + (-ROUND_SHIFT)


def _blend(m, a, b):
    """m ? a : b for m in {0, 1}, in arithmetic: exact for finite a, b (one product is 0, the other the value),
    and without the branch a compiler emits for a select (atan2's octant changes from call to call)."""
    return m * a + (1.0 - m) * b


def sincos(x):
    """(sin x, cos x) of a scalar SX, sharing one reduction."""
    x = x - ca.if_else(ca.fabs(x) < X_MAX, 0.0, x)  # x, or 0 beyond X_MAX; NaN and inf stay NaN
    k = _round(x * _INV_PIO2)
    r = ((x - k * _P1) - k * _P2) - k * _P2T
    z = r * r
    s = r + (z * r) * (_S[0] + z * _horner(z, _S[1:]))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + z * (z * _horner(z, _C)))
    # the quadrant without comparisons (compilers branch on ==): j = k - 4 round(k/4) in {-2, ..., 2} is k mod 4
    # (j = +-2 both mean quadrant 2), and c0, c1 = cos(j pi/2), sin(j pi/2) = 1 - |j|, j (2 - |j|), in {-1, 0, 1};
    # k is an integer below 2^20, so every step is exact
    j = k - 4.0 * _round(0.25 * k)
    aj = ca.fabs(j)
    c0 = 1.0 - aj
    c1 = j * (2.0 - aj)
    return c0 * s + c1 * c, c0 * c - c1 * s


def atan2(y, x):
    """atan2(y, x) of scalar SX."""
    ax, ay = ca.fabs(x), ca.fabs(y)
    swap = ay > ax
    u, v = _blend(swap, ax, ay), _blend(swap, ay, ax)  # u <= v
    a = u / (v + (v == 0))  # in [0, 1]; 0 for x = y = 0
    red = a > 0.4375
    t = _blend(red, (a - 1.0) / (a + 1.0), a)  # atan(a) = pi/4 + atan((a - 1)/(a + 1)) above 7/16
    z = t * t
    w = z * z
    s1 = z * _horner(w, _AT[0::2])
    s2 = w * _horner(w, _AT[1::2])
    r = red * _PIO4_HI - ((t * (s1 + s2) - red * _PIO4_LO) - t)
    r = _blend(swap, _PIO2_HI - (r - _PIO2_LO), r)
    r = _blend(x < 0, _PI_HI - (r - _PI_LO), r)
    return (1.0 - 2.0 * (y < 0)) * r


def flush_tiny(v):
    """v with every entry of magnitude below TINY set to 0 (NaN stays NaN): the law's joint inputs. A resting
    arm's velocity estimate or a denormal joint sample would otherwise make the law's products denormal,
    which costs up to 1.8x the nominal time on x86 without FTZ/DAZ (the runtime sets them; a caller of the
    bare law functions may not). 1e-60 rad or rad/s is zero for any purpose, and the law's highest powers
    of one joint input (r^4 in the cos kernel, four velocity and sine factors in C(q, qd) qd) stay normal
    numbers above it (1e-240 > 2.2e-308); at 1e-100 the band 2e-81..5e-77 still made denormal fourth
    powers. Products of several joints' tiny values can still underflow: FTZ/DAZ covers those."""
    return ca.vertcat(*[v[k] - ca.if_else(ca.fabs(v[k]) < TINY, v[k], 0.0) for k in range(v.numel())])


def _input_of_flushed(arg, nz_in) -> tuple[int, int] | None:
    """(input, entry) if arg is exactly flush_tiny(x) of one input entry x, else None."""
    syms = ca.symvar(arg)
    if len(syms) != 1:
        return None
    for i, entries in enumerate(nz_in):
        for k, x in enumerate(entries):
            if ca.is_equal(x, syms[0]) and ca.is_equal(arg, flush_tiny(x), 4):
                return i, k
    return None


def lower(f: ca.Function, cse: bool = True, hoist: bool = False, keep_atan2: bool = False):
    """f with every sin, cos and atan2 of its SX algorithm replaced by the functions above (sin and cos
    of one argument share the reduction); every other operation is rebuilt as it was.

    hoist=True: returns (core, hoisted). The sin and cos of every flushed input entry, flush_tiny(x) with x
    an entry of an input (the joint angles), are two extra inputs of core instead, `vtrig_sin` and
    `vtrig_cos` (one entry per hoisted x), and hoisted lists those x as (input index, entry index), sorted, in
    that order. core(inputs..., sin, cos) with sin, cos = sincos(flush_tiny(x)) is f, operation for operation:
    the generated C computes them first, vectorized (hicgen/codegen/vtrig.py).

    keep_atan2=True: atan2 stays casadi's OP_ATAN2 in the result, for hicgen/codegen/emit.py, which writes
    each one as a lane of hicgen_atan2 (the same operations as atan2 here); not where an argument is a
    constant (written out as in the public graph, which casadi simplifies there)."""
    ins = f.sx_in()
    nz_in = [[ins[i].nz[k] for k in range(ins[i].nnz())] for i in range(len(ins))]
    outs = [[ca.SX(0)] * f.sparsity_out(i).nnz() for i in range(f.n_out())]
    w: dict[int, ca.SX] = {}
    trig: dict[int, tuple] = {}
    hoisted: dict[tuple[int, int], tuple] = {}
    for k in range(f.n_instructions()):
        op, i_in, i_out = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_INPUT:
            w[i_out[0]] = nz_in[i_in[0]][i_in[1]]
        elif op == ca.OP_OUTPUT:
            outs[i_out[0]][i_out[1]] = w[i_in[0]]
        elif op == ca.OP_CONST:
            w[i_out[0]] = ca.SX(f.instruction_constant(k))
        elif op in (ca.OP_SIN, ca.OP_COS):
            arg = w[i_in[0]]
            key = arg.element_hash()
            if key not in trig:
                entry = _input_of_flushed(arg, nz_in) if hoist else None
                if entry is not None:
                    if entry not in hoisted:
                        hoisted[entry] = (ca.SX.sym(f"vtrig_sin_{len(hoisted)}"), ca.SX.sym(f"vtrig_cos_{len(hoisted)}"))
                    trig[key] = (arg, hoisted[entry])
                else:
                    trig[key] = (arg, sincos(arg))  # keep arg alive: the hash is its node's address
            w[i_out[0]] = trig[key][1][0 if op == ca.OP_SIN else 1]
        elif op == ca.OP_ATAN2:
            y, x = w[i_in[0]], w[i_in[1]]
            # kept for emit.py's batch unless an argument is a constant: there casadi simplifies the written-out
            # formula of the public graph (atan2(0, x) folds to a few operations), which the batch would not
            w[i_out[0]] = (ca.atan2 if keep_atan2 and not (y.is_constant() or x.is_constant()) else atan2)(y, x)
        elif op == ca.OP_PARAMETER:
            raise ValueError(f"{f.name()}: free parameters are not supported")
        elif len(i_in) == 1:
            w[i_out[0]] = ca.SX.unary(op, w[i_in[0]])
        else:
            w[i_out[0]] = ca.SX.binary(op, w[i_in[0]], w[i_in[1]])
    res = [ca.SX(f.sparsity_out(i), ca.vertcat(*outs[i])) if outs[i] else ca.SX(f.sparsity_out(i))
           for i in range(f.n_out())]
    if not hoist:
        return ca.Function(f.name(), ins, res, f.name_in(), f.name_out(), {"cse": cse})
    order = sorted(hoisted)
    sin_in = ca.vertcat(*[hoisted[e][0] for e in order]) if hoisted else ca.SX(0, 1)
    cos_in = ca.vertcat(*[hoisted[e][1] for e in order]) if hoisted else ca.SX(0, 1)
    core = ca.Function(f.name() + "_vtrig_core", [*ins, sin_in, cos_in], res,
                       [*f.name_in(), "vtrig_sin", "vtrig_cos"], f.name_out(), {"cse": cse})
    return core, order
