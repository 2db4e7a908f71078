"""The dense end of hic_tau in the generated C, four lanes at a time: the LDL^T of P B P^T, Y = L_B^-1 P J_S^T,
W = D_B^-1 Y, the Gram product Lambda_S^-1 = Y^T W, its raised LDL^T, the 6x6 solve and tau.

Why: these blocks are ~1100 of hic_tau's ~3700 SX operations, and in scalar C each is a chain of products and
sums over the joints or the task's six directions with the same operations in every row or column. casadi's
scalar SX cannot say "the same operation on six columns", and a packer over the SX graph finds only 3-lane
packs there (bench/README.md): the structural zeros of J_S and casadi's folding of them make the lanes'
graphs differ. Written here as the dense algorithm it is, each column of the two factorizations and each
row of Y, W and the Gram product is a few 4-lane vector operations (GNU C vector extensions, 256-bit AVX), and
each pivot's sum is accumulated in a vector as the columns are done. The 6x6 solve and tau stay scalar. The
AVX2 clone runs the front and this kernel; the generic body, and a build for a target without AVX, run
hic_tau's whole scalar core instead (hicgen/codegen/vtrig.py's dense wrapper picks the core per body): a
256-bit vector in SSE2 or NEON is two halves, and gcc built the kernel's broadcasts through the stack there,
four 8-byte stores read back as 16 bytes, a store-forwarding stall each (the generic body took 2x the time).
The kernel's one-lane form keeps the source valid where GNU vectors are not (-DHICGEN_SCALAR_TRIG, other
compilers), where the whole core runs too; tests/test_dense.py runs both forms.

How it stays the law: hic_tau's body is emit.py's body of the law's *front* (Derivation.hic_front: the same
derivation with the kernel's inputs as outputs, written into the kernel's arrays: P B P^T's lower triangle,
J_S, h + gamma_0, the solve's right-hand side and, for the elbow task, P gamma_0), then this kernel, which
computes what hicgen/symbolic/linalg.py and hic_law.dense_end build as SX, operation for operation: every sum
from its first term in linalg.py's index order, every product's operands grouped as there (x*y and y*x give
the same bits, so a lane's operand order is free; the grouping is not), the damping's selects as casadi
writes if_else. The graph's dense end takes its inputs through hic_law.opaque, copysign(x, x), an identity
casadi does not simplify through: without it casadi re-associates constant factors ((c y) k -> (c k) y for
an entry c y of B and the constant tip pivot's reciprocal k) and the graph is not the arithmetic written
here. copysign(c, c) is c: a constant input is folded anyway, so the generator uses the kernel only where
`folds` finds none but zeros, the tip pivot and the +-1 of J_S (a constant elsewhere in the first column of
P B P^T, as two parallel last joints make, would be refused; the scalar law then runs in every body). What
remains different: where an entry of J_S (and so of Y and W) is a structural zero, the graph leaves its
products out and the kernel adds them, +-0. So the C equals the graph bit for bit, the sign of a zero aside,
wherever the inputs are finite and nothing overflows. Otherwise, where both are finite they are equal, where
the graph's value is not finite the C's is not either, and the C can be NaN where the graph is finite (a
0 * inf the graph leaves out); a non-finite input gives a non-finite torque entry, on which the runtime brakes
(NONFINITE_OUTPUT). tests/test_dense.py checks that claim on any number of joints, both null-space tasks,
structural zeros, constants, ties, inf and NaN wrench entries and a NaN-poisoned stack, and replays the
kernel's statements entry by entry for 1 to 12 joints (every entry read, padding lanes included, is written
first); tests/test_vtrig.py compares every shipped law with its graph.
"""

from __future__ import annotations

import dataclasses

import casadi as ca

LANES = 4


def _pad(k: int, w: int = LANES) -> int:
    return -(-k // w) * w


@dataclasses.dataclass
class Tail:
    """What emit.body needs to write the front of hic_tau and append the kernel (see emit.body's `tail`).

    front_outputs: for each output index of the front Function, the public output index it is (or None for a
    kernel port), and for ports the C array and each nonzero's index in it."""

    lvalues: list                      # per front output: list of C lvalues, one per nonzero
    res_nnz: dict[int, int]            # public output index -> its number of entries (pointers to declare)
    inputs: set[int]                   # public input indices the kernel reads
    decls: list[str]
    lines: list[str]


def ports(front: ca.Function, n: int, m: int, elbow: bool) -> dict[str, int]:
    """{port name: front output index}, checked against the front's output names and sizes."""
    names = [front.name_out(i) for i in range(front.n_out())]
    want = {"dense_A": (n, n), "dense_J": (m, n), "dense_hg": (n, 1), "dense_rhs": (m, 1)}
    if elbow:
        want["dense_g"] = (n, 1)
    out = {}
    for name, shape in want.items():
        if name not in names:
            raise ValueError(f"dense: the front {front.name()} has no output {name!r}")
        k = names.index(name)
        if front.size_out(k) != shape:
            raise ValueError(f"dense: {front.name()}.{name} is {front.size_out(k)}, expected {shape}")
        out[name] = k
    return out


def folds(front: ca.Function, n: int, m: int, elbow: bool) -> list[str]:
    """The kernel's inputs that casadi would fold into the graph's dense end despite hic_law.opaque: constants
    (copysign(c, c) is c), which casadi re-associates with the other constants there ((c y) k -> (c k) y). The
    kernel is used only when there are none but those its arithmetic cannot tell from the graph's: zeros
    (0 x is 0, x + 0 is x, up to the sign of a zero), P B P^T's tip pivot (the tip link's inertia about its axis,
    a constant for every revolute chain) and the +-1 of J_S (a base joint's axis). Empty: the kernel computes
    the graph; else the entries, for the generator's note."""
    out = []
    exprs = front.call(front.sx_in())  # the outputs' expressions (sx_out gives only their names)
    for name, k in ports(front, n, m, elbow).items():
        x, sp = exprs[k], front.sparsity_out(k)
        for e, (r, c) in enumerate(zip(*sp.get_triplet())):
            v = x.nz[e]
            if not v.is_constant():
                continue
            value = float(v)
            if value == 0.0 or (name == "dense_A" and r == c == 0) or (name == "dense_J" and abs(value) == 1.0):
                continue
            out.append(f"{name}[{r}, {c}] = {value!r}")
    return out


def tail(public: ca.Function, front: ca.Function, n: int, m: int, elbow: bool) -> Tail:
    """The kernel after the front of `public` (hic_tau): the front's outputs named as public's are written to
    public's outputs, its ports to the kernel's arrays; the kernel writes tau and pivot_min."""
    pub_out = [public.name_out(i) for i in range(public.n_out())]
    pub_in = [public.name_in(i) for i in range(public.n_in())]
    port = ports(front, n, m, elbow)
    NP, MP = _pad(n), _pad(m)
    arrays = {"dense_A": ("hk_A", NP), "dense_J": ("hk_J", MP), "dense_hg": ("hk_hg", None),
              "dense_rhs": ("hk_rhs", None), "dense_g": ("hk_g", None)}
    lvalues = []
    for k in range(front.n_out()):
        name, sp = front.name_out(k), front.sparsity_out(k)
        rows, cols = sp.get_triplet()
        if name in arrays and port.get(name) == k:
            arr, stride = arrays[name]
            if name == "dense_A" and any(r < c for r, c in zip(rows, cols)):
                raise ValueError("dense: dense_A must be a lower triangle")
            lvalues.append([f"{arr}[{r if stride is None else stride * c + r}]" for r, c in zip(rows, cols)])
        elif name in pub_out:
            o = pub_out.index(name)
            if public.sparsity_out(o) != sp:
                raise ValueError(f"dense: the front's {name} is not shaped as {public.name()}'s")
            lvalues.append([f"r{o}[{e}]" for e in range(sp.nnz())])
        else:
            raise ValueError(f"dense: the front's output {name!r} is neither a port nor an output of {public.name()}")
    missing = set(pub_out) - {front.name_out(k) for k in range(front.n_out())} - {"tau", "pivot_min"}
    if missing or "tau" not in pub_out or "pivot_min" not in pub_out:
        raise ValueError(f"dense: {public.name()}'s outputs {sorted(missing)} are written by neither the front nor the kernel")
    for name in ("w_S", "pivot_bound", "mu_fallback"):
        if name not in pub_in:
            raise ValueError(f"dense: {public.name()} has no input {name!r}")
    io = dict(tau=pub_out.index("tau"), pivot_min=pub_out.index("pivot_min"), w_S=pub_in.index("w_S"),
              bound=pub_in.index("pivot_bound"), value=pub_in.index("mu_fallback"))
    written = {arrays[name][0]: {int(lv[lv.index("[") + 1:-1]) for lv in lvalues[k]} for name, k in port.items()}
    reads = _reads(n, m) | {"hk_hg": set(range(n)), "hk_rhs": set(range(m)), "hk_g": set(range(n))}
    zero = {arr: sorted(reads[arr] - written[arr]) for arr in written}
    decls = [f"  casadi_real hk_A[{n * NP}], hk_J[{n * MP}], hk_hg[{n}], hk_rhs[{m}];"]
    if elbow:
        decls.append(f"  casadi_real hk_g[{n}];")
    decls.append("  /* the entries the kernel reads that the front does not write: the upper triangle's and padding "
                 "lanes, structural zeros */")
    for arr, ks in zero.items():
        decls += [f"  {' '.join(f'{arr}[{k}]=0.;' for k in ks[i:i + 8])}" for i in range(0, len(ks), 8)]
    lines = (["  /* hicgen: the dense end of the law, four lanes at a time (hicgen/codegen/dense.py) */",
              "#if HICGEN_TRIG_LANES == 4"] + kernel(n, m, elbow, io, LANES) + ["#else"]
             + kernel(n, m, elbow, io, 1) + ["#endif"])
    res_nnz = {o: public.nnz_out(o) for o in range(public.n_out())}
    return Tail(lvalues, res_nnz, {io["w_S"], io["bound"], io["value"]}, decls, lines)


def _reads(n: int, m: int) -> dict[str, set[int]]:
    """The entries of hk_A and hk_J that the kernel reads, in either lane width."""
    NP, MP = _pad(n), _pad(m)
    A, J = set(), set()
    for w in (LANES, 1):
        for j in range(n):
            A.add(NP * j + j)
            A |= {NP * j + g + l for g in _groups(j + 1, n, w) for l in range(w)}
            J |= {MP * j + g + l for g in _groups(0, m, w) for l in range(w)}
            J |= {MP * j + c for c in range(m)}
    return {"hk_A": A, "hk_J": J}


def _groups(lo: int, hi: int, w: int) -> list[int]:
    """The first lane of each group of w lanes that covers lanes [lo, hi)."""
    return list(range((lo // w) * w, hi, w)) if hi > lo else []


def _ldl(out: list, w: int, A: str, L: str, d: str, r: str, n: int, S: int, raise_=None, d_raw: str | None = None):
    """linalg.ldl_raised of the n x n matrix whose column j is A[S j .. S j + n) (lower triangle read): L's
    columns into L (the same layout), the pivots into d, their reciprocals 2 / (2 d) into r; raise_ = (bound,
    value) C expressions: d_j = if_else(d_raw >= bound || d_raw > value, d_raw, value) as casadi writes it,
    d_raw into d_raw."""
    acc = f"{L}_acc"  # lane j: the pivot's sum over the columns k < j done so far, sq(L_jk) d_k from k = 0 on
    out.append(f"  casadi_real {acc}[{_pad(n, w)}];")
    out.append(f"  (void){acc};")
    for j in range(n):
        out.append("  {")
        out.append("    casadi_real hs, hp;" if raise_ is not None else "    casadi_real hp;")
        out.append(f"    hp={A}[{S * j + j}];" if j == 0 else f"    hp=({A}[{S * j + j}]-{acc}[{j}]);")
        if d_raw is not None:
            out.append(f"    {d_raw}[{j}]=hp;")
        if raise_ is None:
            out.append(f"    {d}[{j}]=hp;")
        else:
            bound, value = raise_
            out.append(f"    hs=(({bound}<=hp)||({value}<hp));")
            out.append(f"    {d}[{j}]=((hs?hp:0)+((!hs)?{value}:0));")
        out.append(f"    {r}[{j}]=(2.0/(2.*{d}[{j}]));")
        out.append("  }")
        for g in _groups(j + 1, n, w):
            out.append("  {")
            out.append("    hicgen_vd v, t, u;" if j else "    hicgen_vd v;")
            out.append(f"    HICGEN_COPY(&v, {A} + {S * j + g}, sizeof v);")
            if j == 0:
                out.append(f"    v=(v*{r}[0]);")
            else:
                for k in range(j):
                    out.append(f"    HICGEN_COPY(&u, {L} + {S * k + g}, sizeof u);")
                    term = f"((u*{L}[{S * k + j}])*{d}[{k}])"
                    out.append(f"    t={term};" if k == 0 else f"    t=(t+{term});")
                out.append(f"    v=((v-t)*{r}[{j}]);")
            out.append(f"    HICGEN_COPY({L} + {S * j + g}, &v, sizeof v);")
            # the pivots' sums, lanes i > j: sq(L_ij) d_j added (every pivot sums its columns in order)
            if j == 0:
                out.append(f"    v=((v*v)*{d}[0]);")
            else:
                out.append(f"    HICGEN_COPY(&u, {acc} + {g}, sizeof u);")
                out.append(f"    v=(u+((v*v)*{d}[{j}]));")
            out.append(f"    HICGEN_COPY({acc} + {g}, &v, sizeof v);")
            out.append("  }")


def _rows_times(out: list, w: int, dst: str, at: int, src: str, coef, k_range, lanes: tuple[int, int], S: int):
    """dst[at + lanes] = sum over k in k_range of src row k [lanes] * coef(k), accumulated from the first k."""
    for g in _groups(*lanes, w):
        out.append("  {")
        out.append("    hicgen_vd v, u;")
        for n_, k in enumerate(k_range):
            out.append(f"    HICGEN_COPY(&u, {src} + {S * k + g}, sizeof u);")
            out.append(f"    v=(u*{coef(k)});" if n_ == 0 else f"    v=(v+(u*{coef(k)}));")
        out.append(f"    HICGEN_COPY({dst} + {at + g}, &v, sizeof v);")
        out.append("  }")


def kernel(n: int, m: int, elbow: bool, io: dict, w: int) -> list[str]:
    """The kernel's statements for lanes of width w (4: hicgen_vd is 4 doubles; 1: it is a double)."""
    NP, MP = _pad(n), _pad(m)
    x = lambda i: f"x{io[i]}[0]"  # noqa: E731 (a scalar input)
    out = [f"  {{",
           f"  casadi_real hk_L[{n * NP}], hk_d[{n}], hk_r[{n}], hk_Y[{n * MP}], hk_W[{n * MP}], hk_G[{m * MP}];",
           f"  casadi_real hk_LL[{m * MP}], hk_dl[{m}], hk_dr[{m}], hk_rl[{m}], hk_y[{m}], hk_x[{m}];",
           "  (void)hk_L; (void)hk_LL;  /* one joint: L_B has no entry below its diagonal */"]
    # P B P^T = L_B D_B L_B^T (hic_law.joint_space_factor: linalg.ldl)
    _ldl(out, w, "hk_A", "hk_L", "hk_d", "hk_r", n, NP)
    # Y = L_B^-1 P J_S^T (linalg.ldl_forward): row i of P J_S^T is column n-1-i of J_S; rows of Y as lanes
    for i in range(n):
        for g in _groups(0, m, w):
            out.append("  {")
            out.append("    hicgen_vd v, t, u;" if i else "    hicgen_vd v;")
            out.append(f"    HICGEN_COPY(&v, hk_J + {MP * (n - 1 - i) + g}, sizeof v);")
            for k in range(i):
                out.append(f"    HICGEN_COPY(&u, hk_Y + {MP * k + g}, sizeof u);")
                out.append(f"    t=(u*hk_L[{NP * k + i}]);" if k == 0 else f"    t=(t+(u*hk_L[{NP * k + i}]));")
            if i:
                out.append("    v=(v-t);")
            out.append(f"    HICGEN_COPY(hk_Y + {MP * i + g}, &v, sizeof v);")
            out.append("  }")
    # W = D_B^-1 Y (linalg.scale_rows)
    for k in range(n):
        for g in _groups(0, m, w):
            out.append(f"  {{ hicgen_vd v; HICGEN_COPY(&v, hk_Y + {MP * k + g}, sizeof v); v=(v*hk_r[{k}]); "
                       f"HICGEN_COPY(hk_W + {MP * k + g}, &v, sizeof v); }}")
    # the upper triangle of Y^T W (linalg.symmetric_product: G_ij = dot(Y[:, i], W[:, j]), j >= i), row i in lanes
    for i in range(m):
        _rows_times(out, w, "hk_G", MP * i, "hk_W", lambda k, i=i: f"hk_Y[{MP * k + i}]", range(n), (i, m), MP)
    # its LDL^T, short pivots raised (hic_law.lambda_S_factor: linalg.ldl_raised); G's row j is its column j
    _ldl(out, w, "hk_G", "hk_LL", "hk_dl", "hk_rl", m, MP, raise_=(x("bound"), x("value")), d_raw="hk_dr")
    # pivot_min = min_of(d_raw) (linalg.min_of: if_else(v < out, v, out) as casadi writes it)
    out.append("  {")
    out.append("    casadi_real hm=hk_dr[0], hc;")
    for j in range(1, m):
        out.append(f"    hc=(hk_dr[{j}]<hm); hm=((hc?hk_dr[{j}]:0)+((!hc)?hm:0));")
    out.append(f"    r{io['pivot_min']}[0]=hm;")
    out.append("  }")
    if elbow:  # J_S B^-1 gamma_0 = W^T L_B^-1 P gamma_0 (hic_law.inner_loop_tau), then rhs - it
        out.append("  {")
        out.append(f"    casadi_real hz[{n}]" + (", hs;" if n > 1 else ";"))
        out.append(f"    casadi_real hj[{MP}];")
        for i in range(n):
            for k in range(i):
                t = f"(hk_L[{NP * k + i}]*hz[{k}])"
                out.append(f"    hs={t};" if k == 0 else f"    hs=(hs+{t});")
            out.append(f"    hz[{i}]=hk_g[{i}];" if i == 0 else f"    hz[{i}]=(hk_g[{i}]-hs);")
        _rows_times(out, w, "hj", 0, "hk_W", lambda k: f"hz[{k}]", range(n), (0, m), MP)
        out += [f"    hk_rhs[{j}]=(hk_rhs[{j}]-hj[{j}]);" for j in range(m)]
        out.append("  }")
    # wrench = (L diag(d) L^T)^-1 rhs (linalg.ldl_solve), scalar: a chain through every entry
    out.append("  {")
    out.append("    casadi_real hs;")
    for i in range(m):
        for k in range(i):
            t = f"(hk_LL[{MP * k + i}]*hk_y[{k}])"
            out.append(f"    hs={t};" if k == 0 else f"    hs=(hs+{t});")
        out.append(f"    hk_y[{i}]=hk_rhs[{i}];" if i == 0 else f"    hk_y[{i}]=(hk_rhs[{i}]-hs);")
    for i in reversed(range(m)):
        for n_, k in enumerate(range(i + 1, m)):
            t = f"(hk_LL[{MP * i + k}]*hk_x[{k}])"
            out.append(f"    hs={t};" if n_ == 0 else f"    hs=(hs+{t});")
        yr = f"(hk_y[{i}]*hk_rl[{i}])"
        out.append(f"    hk_x[{i}]={yr};" if i == m - 1 else f"    hk_x[{i}]=({yr}-hs);")
    # tau = (h + gamma_0) + J_S^T (w_S + wrench), J_S^T's rows by columns of J_S
    out += [f"    hk_y[{c}]=(x{io['w_S']}[{c}]+hk_x[{c}]);" for c in range(m)]
    for i in range(n):
        for c in range(m):
            t = f"(hk_J[{MP * i + c}]*hk_y[{c}])"
            out.append(f"    hs={t};" if c == 0 else f"    hs=(hs+{t});")
        out.append(f"    r{io['tau']}[{i}]=(hk_hg[{i}]+hs);")
    out.append("  }")
    out.append("  }")
    if w == 1:  # one lane: doubles, also where hicgen_vd is four (the generic body's kernel)
        out = [line.replace("hicgen_vd", "casadi_real").replace("HICGEN_COPY(", "HICGEN_COPY1(") for line in out]
    return out
