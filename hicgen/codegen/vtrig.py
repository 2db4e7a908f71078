"""The sin and cos of the joint inputs, computed first and four lanes at a time, in the generated C.

Why: written out in scalar SX (hicgen/symbolic/elementary.py), the 7 joint angles' sincos were ~490 of
hic_tau's ~3900 SX instructions, one long dependency chain per angle. They depend on the inputs only, so
they can be computed before the rest, as one vector computation: `elementary.lower(f, hoist=True)` gives
the law with them as two extra inputs (the "core"), and each public function's body becomes

    gather the flushed joint inputs into lanes (padded with 0) -> hicgen_sincos on 4 lanes at a time
    -> the core, inlined, with the lanes' sin and cos as its two extra inputs

The operations are those of `sincos(flush_tiny(x))` in elementary.py, in the same order and without
contraction (-ffp-contract=off, no fast-math), so every lane gives the bits the scalar graph gives: the C
equals the law's .casadi file bit for bit (tests/test_vtrig.py), the CPU clones equal each other, and
`-DHICGEN_SCALAR_TRIG` (one lane, plain C99) equals both.

The vectors are GNU C vector extensions (gcc, clang): in the generic x86-64 body they are pairs of SSE2
operations, in the AVX2 body 256-bit ones. Any other compiler gets the scalar lane.

`wrap` edits casadi's generated source: the public function's body is replaced by the gather and a call
of the core's body (always inlined), and the core's own exported API is removed (it is not part of the
library's interface).
"""

from __future__ import annotations

import re

from hicgen.symbolic import elementary as el

LANES = 4


def _c(v: float) -> str:
    """A C double literal that reads back as exactly v (repr is the shortest round-trip form)."""
    text = repr(float(v))
    return text if ("e" in text or "." in text) else text + "."


_PRELUDE = r"""/* hicgen: the sin and cos of the joint inputs, four lanes at a time (hicgen/codegen/vtrig.py). The same
   operations, in the same order, as sincos(flush_tiny(x)) of hicgen/symbolic/elementary.py, so each lane's
   result is bit for bit the law graph's; -DHICGEN_SCALAR_TRIG: one lane, plain C. */
#if defined(__GNUC__) && !defined(HICGEN_SCALAR_TRIG)
#define HICGEN_TRIG_LANES 4
typedef double hicgen_vd __attribute__((vector_size(32)));
typedef long long hicgen_vm __attribute__((vector_size(32)));
#define HICGEN_ABS(x) ((hicgen_vd)((hicgen_vm)(x) & 0x7fffffffffffffffLL))
#define HICGEN_AND(m, x) ((hicgen_vd)((m) & (hicgen_vm)(x)))
#define HICGEN_NOT(m) (~(m))
#define HICGEN_INLINE static inline __attribute__((always_inline))
#define HICGEN_COPY __builtin_memcpy
#define HICGEN_ONE {1., 1., 1., 1.}
#else
#define HICGEN_TRIG_LANES 1
typedef casadi_real hicgen_vd;
typedef int hicgen_vm;
#define HICGEN_ABS(x) fabs(x)
#define HICGEN_AND(m, x) ((m) ? (x) : 0.)
#define HICGEN_NOT(m) (!(m))
#define HICGEN_COPY(d, s, n) (*(d) = *(s))
#define HICGEN_ONE 1.
#if defined(__GNUC__)
#define HICGEN_INLINE static inline __attribute__((always_inline))
#else
#define HICGEN_INLINE static
#endif
#endif

@SINCOS@/* lane by lane, x[0..HICGEN_TRIG_LANES) -> s, c: the sine and cosine of flush_tiny(x) */
HICGEN_INLINE void hicgen_sincos(const casadi_real* x_in, casadi_real* s_out, casadi_real* c_out) {
  hicgen_vd x, k, r, z, ps, pc, s, c, hz, w, j, aj, c0, c1, so, co;
  hicgen_vm m;
  HICGEN_COPY(&x, x_in, sizeof x);
  m = HICGEN_ABS(x) < @TINY@;  /* flush_tiny: |x| < TINY is 0 */
  x = x - HICGEN_AND(m, x);
  m = HICGEN_NOT(HICGEN_ABS(x) < @X_MAX@);  /* |x| >= X_MAX is taken as 0; NaN, inf stay NaN */
  x = x - HICGEN_AND(m, x);
  k = (x * @INV_PIO2@ + @SHIFT@) + @NSHIFT@;  /* round(x 2/pi) */
  r = ((x - k * @P1@) - k * @P2@) - k * @P2T@;
  z = r * r;
  ps = @S1@ + z * (@S2@ + z * (@S3@ + z * (@S4@ + z * @S5@)));
  s = r + (z * r) * (@S0@ + z * ps);
  pc = @C0@ + z * (@C1@ + z * (@C2@ + z * (@C3@ + z * (@C4@ + z * @C5@))));
  hz = 0.5 * z;
  w = 1. - hz;
  c = w + (((1. - w) - hz) + z * (z * pc));
  j = k - 4. * ((0.25 * k + @SHIFT@) + @NSHIFT@);  /* k mod 4 in {-2, ..., 2} */
  aj = HICGEN_ABS(j);
  c0 = 1. - aj;
  c1 = j * (2. - aj);
  so = c0 * s + c1 * c;
  co = c0 * c - c1 * s;
  HICGEN_COPY(s_out, &so, sizeof so);
  HICGEN_COPY(c_out, &co, sizeof co);
}

@ATAN2@/* lane by lane, y, x[0..HICGEN_TRIG_LANES) -> t: the angle of (x, y), as the atan2 of elementary.py (its octant
   by the same exact blends m a + (1 - m) b, the comparisons as 0 or 1) */
HICGEN_INLINE void hicgen_atan2(const casadi_real* y_in, const casadi_real* x_in, casadi_real* t_out) {
  const hicgen_vd hicgen_one = HICGEN_ONE;
  hicgen_vd y, x, ax, ay, swap, u, v, a, red, t, z, w, s1, s2, r, neg;
  HICGEN_COPY(&y, y_in, sizeof y);
  HICGEN_COPY(&x, x_in, sizeof x);
  ax = HICGEN_ABS(x);
  ay = HICGEN_ABS(y);
  swap = HICGEN_AND(ax < ay, hicgen_one);
  u = swap * ax + (1. - swap) * ay;
  v = swap * ay + (1. - swap) * ax;
  a = u / (v + HICGEN_AND(v == 0., hicgen_one));
  red = HICGEN_AND(0.4375 < a, hicgen_one);
  t = red * ((a - 1.) / (a + 1.)) + (1. - red) * a;
  z = t * t;
  w = z * z;
  s1 = z * @AT_EVEN@;
  s2 = w * @AT_ODD@;
  r = red * @PIO4_HI@ - ((t * (s1 + s2) - red * @PIO4_LO@) - t);
  r = swap * (@PIO2_HI@ - (r - @PIO2_LO@)) + (1. - swap) * r;
  neg = HICGEN_AND(x < 0., hicgen_one);
  r = neg * (@PI_HI@ - (r - @PI_LO@)) + (1. - neg) * r;
  r = (1. - 2. * HICGEN_AND(y < 0., hicgen_one)) * r;
  HICGEN_COPY(t_out, &r, sizeof r);
}
"""


def check_core(f, core, tail=None) -> None:
    """The core runs in the public function's work arrays (the runtime sizes them from the public function);
    a front with a dense tail (hicgen/codegen/dense.py) writes only the public function's outputs."""
    if tail is None and (core.sz_res() > f.sz_res() or core.sz_iw() > f.sz_iw() or core.sz_w() > f.sz_w()):
        raise RuntimeError(f"vtrig: {core.name()} needs more work memory than {f.name()}")
    # a front's body is emit.py's and the kernel's: locals only, no casadi work array


def core_spec(f, core, hoisted, tail=None, scalar=None) -> dict:
    """The `cores` entry of `wrap` for public function f and its core (elementary.lower(..., hoist=True));
    tail: the core is f's front, followed by that dense kernel (emit.body), and scalar = (core, hoisted) is
    f's whole core, which the bodies without AVX run (see _dense_wrapper)."""
    check_core(f, core, tail)
    if tail is not None:
        if scalar is None or scalar[1] != hoisted:
            raise ValueError(f"vtrig: {f.name()}: a front needs the whole core, with the same hoisted inputs")
        check_core(f, scalar[0])
    return dict(core=core.name(), hoisted=hoisted, n_in=f.n_in(), core_sz_arg=max(core.sz_arg(), scalar[0].sz_arg())
                if tail is not None else core.sz_arg(), input_names=f.name_in(), function=core, tail=tail,
                scalar=None if scalar is None else scalar[0])


def _horner(var: str, coeffs) -> str:
    """elementary._horner(var, coeffs) as a C expression (the same grouping)."""
    acc = _c(coeffs[-1])
    for c in reversed(coeffs[:-1]):
        acc = f"({_c(c)} + {var} * {acc})"
    return acc


def prelude(sincos: bool = True, atan2: bool = True, dense: bool = False) -> str:
    """The C of hicgen_sincos and hicgen_atan2 (those asked for: an unused static function is an error under
    -Werror), their constants those of hicgen/symbolic/elementary.py; dense: the macros of the dense kernel
    (hicgen/codegen/dense.py)."""
    consts = dict(TINY=el.TINY, X_MAX=el.X_MAX, INV_PIO2=el._INV_PIO2, SHIFT=el.ROUND_SHIFT, NSHIFT=-el.ROUND_SHIFT,
                  P1=el._P1, P2=el._P2, P2T=el._P2T, **{f"S{i}": v for i, v in enumerate(el._S)},
                  **{f"C{i}": v for i, v in enumerate(el._C)})
    consts.update(PIO4_HI=el._PIO4_HI, PIO4_LO=el._PIO4_LO, PIO2_HI=el._PIO2_HI, PIO2_LO=el._PIO2_LO, PI_HI=el._PI_HI,
                  PI_LO=el._PI_LO)
    text = _PRELUDE.replace("@AT_EVEN@", _horner("w", el._AT[0::2])).replace("@AT_ODD@", _horner("w", el._AT[1::2]))
    for key, v in consts.items():
        text = text.replace(f"@{key}@", _c(v))
    sincos_at, atan2_at = text.index("@SINCOS@"), text.index("@ATAN2@")
    text = (text[:sincos_at] + (text[sincos_at + len("@SINCOS@"):atan2_at] if sincos else "")
            + (text[atan2_at + len("@ATAN2@"):] if atan2 else ""))
    if "@" in text:
        raise AssertionError("vtrig: a constant of the prelude is not filled in")
    return text + (_WIDE_PRELUDE if dense else "")


_EXPORT = re.compile(r"^CASADI_SYMBOL_EXPORT int (\w+)\(const casadi_real\*\* arg, casadi_real\*\* res, "
                     r"casadi_int\* iw, casadi_real\* w, int mem\)\{\n(?:.*\n)?  return (casadi_f\d+)\(arg, res, iw, w, mem\);\n\}$",
                     re.M)
_BODY_HEAD = "static int {body}(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {{"


def bodies(source: str) -> dict[str, str]:
    """{public function name: the casadi_fN body it calls} of a casadi-generated source."""
    found = {m.group(1): m.group(2) for m in _EXPORT.finditer(source)}
    if not found:
        raise ValueError("vtrig: no casadi entry point (CASADI_SYMBOL_EXPORT int name(arg, res, iw, w, mem)) in the source")
    return found


def _function_span(source: str, head: str) -> tuple[int, int]:
    i = source.index(head)
    j = source.index("\n}\n", i) + 3
    return i, j


_ARGS = "const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem"
_WIDE_PRELUDE = """/* hicgen: hic_tau runs its front and the four-lane dense kernel (hicgen/codegen/dense.py) where the body is
   compiled for AVX (the AVX2 clone, or a build for an AVX target); elsewhere its whole scalar core: a 256-bit
   GNU vector in SSE2 or NEON is two halves, and gcc builds its broadcasts through the stack there */
#if HICGEN_TRIG_LANES == 4 && defined(__AVX__)
#define HICGEN_DENSE_WIDE 1
#else
#define HICGEN_DENSE_WIDE 0
#endif
#define HICGEN_COPY1(d, s, n) (*(d) = *(s))
"""


def _dense_wrapper(body: str, lines: list[str], core_body: str, scalar_body: str) -> str:
    """The public function of a core with a dense tail (hicgen/codegen/dense.py): its body (gather, sincos,
    then a core) as an inlined function of the core to run, and two clones chosen when the library is loaded
    (an ifunc, as target_clones makes them): the AVX2 one runs the front and its four-lane kernel, the generic
    one the whole scalar core, the graph's own order (a 256-bit vector in SSE2 is two halves, and gcc builds
    its broadcasts through the stack there, four 8-byte stores read back as 16 bytes: a store-forwarding
    stall each; the generic body took 2x the time). Without clones, as HICGEN_DENSE_WIDE says."""
    from hicgen.codegen.cfix import CLONES_CONDITION

    call = f"  return {core_body}(a, res, iw, w, mem);"
    if lines[-3:] != [call, "}", ""]:
        raise AssertionError(f"vtrig: the wrapper of {body} does not end with the core's call")
    return "\n".join([
        f"HICGEN_INLINE int {body}_wide({_ARGS}, int hicgen_wide) {{", *lines[1:-3],
        f"  return hicgen_wide ? {core_body}(a, res, iw, w, mem) : {scalar_body}(a, res, iw, w, mem);", "}",
        f"#if {CLONES_CONDITION}",
        f"__attribute__((target(\"avx2\"))) static int {body}_avx2({_ARGS}) {{",
        f"  return {body}_wide(arg, res, iw, w, mem, HICGEN_TRIG_LANES == 4);", "}",
        f"static int {body}_default({_ARGS}) {{",
        f"  return {body}_wide(arg, res, iw, w, mem, HICGEN_DENSE_WIDE);", "}",
        "/* the resolver runs while the loader relocates, before a sanitizer's runtime is up: not instrumented */",
        f"__attribute__((no_sanitize(\"address\", \"undefined\"))) static int (*{body}_resolve(void))({_ARGS}) {{",
        "  __builtin_cpu_init();",
        f"  return __builtin_cpu_supports(\"avx2\") ? {body}_avx2 : {body}_default;", "}",
        f"static __attribute__((ifunc(\"{body}_resolve\"))) int {body}({_ARGS});",
        "#else",
        f"static int {body}({_ARGS}) {{",
        f"  return {body}_wide(arg, res, iw, w, mem, HICGEN_DENSE_WIDE);", "}",
        "#endif",
        "",
    ])


def wrapper(body: str, core_body: str, n_in: int, core_sz_arg: int, hoisted: list[tuple[int, int]],
            input_names: list[str], scalar_body: str | None = None) -> str:
    """The public function's new body: gather the hoisted inputs into lanes, hicgen_sincos, then the core
    (scalar_body: the core is a front with a dense kernel, and scalar_body the whole core; see _dense_wrapper)."""
    m = len(hoisted)
    if m == 0:
        raise ValueError(f"vtrig: {body} hoists no input (a function without joint sincos is not wrapped)")
    lanes = -(-m // LANES) * LANES
    gathered = [f"  x[{j}] = arg[{i}] ? arg[{i}][{k}] : 0;  /* {input_names[i]}[{k}] */" for j, (i, k) in enumerate(hoisted)]
    gathered += [f"  x[{j}] = 0;  /* padding lane */" for j in range(m, lanes)]
    args = [f"  a[{i}] = arg[{i}];" for i in range(n_in)] + [f"  a[{n_in}] = s;", f"  a[{n_in + 1}] = c;"]
    args += [f"  a[{i}] = 0;" for i in range(n_in + 2, core_sz_arg)]
    lines = [
        _BODY_HEAD.format(body=body),
        f"  casadi_real x[{lanes}], s[{lanes}], c[{lanes}];",
        f"  const casadi_real* a[{core_sz_arg}];",
        "  int i;",
        *gathered,
        f"  for (i = 0; i < {lanes}; i += HICGEN_TRIG_LANES) hicgen_sincos(x + i, s + i, c + i);",
        *args,
        f"  return {core_body}(a, res, iw, w, mem);",
        "}",
        "",
    ]
    return "\n".join(lines) if scalar_body is None else _dense_wrapper(body, lines, core_body, scalar_body)


def _core_head(core_body: str) -> str:
    """A core's head, inlined."""
    return f"HICGEN_INLINE int {core_body}({_ARGS})"


def _drop_api(source: str, header: str, name: str) -> tuple[str, str]:
    """Remove the exported API of function `name` (its entry point and metadata functions) from the source
    and the header, and casadi's comment line naming it."""
    start = re.compile(rf"^CASADI_SYMBOL_EXPORT [^\n]*\b{name}(_\w+)?\(")
    out, skipping = [], False
    for line in source.split("\n"):
        if skipping:
            skipping = line != "}"
            continue
        if start.match(line):
            skipping = not line.rstrip().endswith("}")
            continue
        if line.startswith(f"/* {name}:("):
            continue
        out.append(line)
    src = re.sub(r"\n{3,}", "\n\n", "\n".join(out))
    hdr = "\n".join(line for line in header.split("\n") if not re.search(rf"\b{name}(_\w+)?\b", line))
    return src, hdr


def _drop_unused_sparsities(source: str) -> str:
    """Remove casadi's sparsity arrays (casadi_sN) that only the removed core APIs used."""
    for name in re.findall(r"^static const casadi_int (casadi_s\d+)\[", source, re.M):
        if len(re.findall(rf"\b{name}\b", source)) == 2:  # its #define and its definition
            # the definition may run over several lines (a sparsity of many nonzeros), to its "};"
            source = re.sub(rf"^(#define {name} .*|static const casadi_int {name}\[[^;]*;)\n", "", source, flags=re.M)
    return source


def wrap(source: str, header: str, cores: dict[str, dict]) -> tuple[str, str]:
    """source, header with each public function of `cores` computed as gather + hicgen_sincos + its core.

    cores: {public name: core_spec(...)}: the core's name in the same source, its hoisted (input, entry) list,
    the public function's n_in and input names, the core's sz_arg, and the core Function itself (its body is
    emit.py's)."""
    from hicgen.codegen import emit  # emit imports this module

    if not cores:
        return source, header
    found = bodies(source)
    for name, spec in cores.items():
        if name not in found or spec["core"] not in found:
            raise ValueError(f"vtrig: {name} or its core {spec['core']} is not in the generated source")
        body, core_body = found[name], found[spec["core"]]
        scalar = spec.get("scalar")
        if scalar is not None and scalar.name() not in found:
            raise ValueError(f"vtrig: the whole core {scalar.name()} of {name} is not in the generated source")
        i, j = _function_span(source, _BODY_HEAD.format(body=body))
        source = source[:i] + wrapper(body, core_body, spec["n_in"], spec["core_sz_arg"], spec["hoisted"],
                                      spec["input_names"], None if scalar is None else found[scalar.name()]) + source[j:]
        for fn, tail in [(spec["function"], spec.get("tail"))] + ([(scalar, None)] if scalar is not None else []):
            cb = found[fn.name()]
            head = _BODY_HEAD.format(body=cb)
            if head not in source:
                raise ValueError(f"vtrig: the body {cb} of {fn.name()} is not in the generated source")
            inline_head = _core_head(cb) + " {"
            source = source.replace(head, inline_head)
            # emit.py writes every core's body: the atan2 batch if any, each input and output pointer read once
            i = source.index(inline_head)
            i = source.index("\n", i) + 1  # the body after its head line
            j = source.index("\n}\n", i)
            source = source[:i] + "\n".join(emit.body(fn, tail=tail)) + source[j:]
            source, header = _drop_api(source, header, fn.name())
    source = _drop_unused_sparsities(source)
    # the prelude before the first casadi function body (the helpers and constants precede it)
    first = re.search(r"^(?:HICGEN_INLINE |static )int casadi_f\d+(?:_wide)?\(", source, re.M).start()
    comment = source.rfind("\n/* ", 0, first)
    at = comment + 1 if comment != -1 and source.count("\n", comment + 1, first) == 1 else first
    declarations = "".join(f"{_core_head(found[fn.name()])};\n" for spec in cores.values()
                           for fn in (spec["function"], spec.get("scalar")) if fn is not None)
    kernels = prelude(sincos="hicgen_sincos(" in source, atan2="hicgen_atan2(" in source,
                      dense=any(spec.get("tail") is not None for spec in cores.values()))
    source = source[:at] + kernels + "\n" + declarations + "\n" + source[at:]
    return source, header
