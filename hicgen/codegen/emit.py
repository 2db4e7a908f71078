"""A core's C body emitted from its SX instructions, with its atan2 computed together, four lanes at a time.

casadi's code generator writes each atan2 right before its first use, so the atan2 of hic_tau (the three
Euler angles of the tool, and on the LWR4+ the elbow's angle) sit in as many places, each a long chain of ~55 scalar
operations. Here the body is written from the core's SX algorithm (elementary.lower(..., hoist=True,
keep_atan2=True)), one statement per instruction, its value named after a slot free at that point (as
casadi names its work slots: gcc allocates registers better from that than from one variable per value), in
three parts:

1. the instructions the atan2 arguments depend on;
2. the atan2, gathered into lanes: hicgen_atan2 (hicgen/codegen/vtrig.py), the operations of
   elementary.atan2 in the same order, so each lane gives the scalar graph's bits;
3. every other instruction.

In a body with an atan2 batch (hic_tau, forward_kinematics), parts 1 and 3 are each in the order of
`schedule` (a depth-first walk from the outputs, Sethi-Ullman operand order), which keeps fewer values
live at once than casadi's order; the others keep casadi's order (see `body`). Every core is written
here, with or without atan2. Each input's and output's
pointer is read once at the top, a NULL input pointing at zeros and a NULL output at a scratch array:
casadi's `arg[i] ? arg[i][j] : 0` and `if (res[i]) res[i][j] = ...` test and branch at every entry (and, as
a store through res may alias the pointer arrays, reload the pointer), ~230-300 x86 instructions per
hic_tau call. As in casadi's C, the inputs and outputs must not overlap.

The C is the same graph as the public function's `.casadi` file, operation for operation (the scalar
operations are written as casadi writes them, and reordering them changes no rounding), so the bit identity
of tests/test_vtrig.py holds. An atan2 whose arguments depend on another atan2 is refused (the batch needs
them independent).
"""

from __future__ import annotations

import casadi as ca

from hicgen.codegen.vtrig import LANES, _c

_BIN = {ca.OP_ADD: "({a}+{b})", ca.OP_SUB: "({a}-{b})", ca.OP_MUL: "({a}*{b})", ca.OP_DIV: "({a}/{b})",
        ca.OP_LT: "({a}<{b})", ca.OP_LE: "({a}<={b})", ca.OP_EQ: "({a}=={b})", ca.OP_NE: "({a}!={b})",
        ca.OP_OR: "({a}||{b})", ca.OP_AND: "({a}&&{b})", ca.OP_IF_ELSE_ZERO: "({a}?{b}:0)"}
_UN = {ca.OP_NEG: "(-{a})", ca.OP_SQ: "casadi_sq({a})", ca.OP_TWICE: "(2.*{a})", ca.OP_FABS: "casadi_fabs({a})",
       ca.OP_SQRT: "sqrt({a})", ca.OP_FLOOR: "floor({a})", ca.OP_NOT: "(!{a})", ca.OP_ASSIGN: "{a}",
       ca.OP_INV: "(1./{a})"}


def _literal(v: float) -> str:
    text = _c(v)
    if text in ("inf.", "-inf.", "nan."):
        raise ValueError(f"emit: a non-finite constant ({v}) has no C literal here")
    return f"({text})" if text.startswith("-") else text


def _sethi_ullman(ks, ins, deps) -> dict[int, int]:
    """Each instruction's register need, as Sethi and Ullman number an expression tree (the DAG taken as a
    tree): a leaf needs 1 (a constant 0: it is a literal), an operation the most of its operands' needs,
    each plus the number of operands evaluated before it, the larger first."""
    inside, need = set(ks), {}
    for k in ks:  # ks is in a topological order
        if ins[k][0] == ca.OP_CONST:
            need[k] = 0
            continue
        c = sorted((need.get(j, 1) for j in deps[k] if j in inside), reverse=True)
        need[k] = max([c[i] + i for i in range(len(c))] + [1])
    return need


def schedule(ks, ins, deps) -> list[int]:
    """ks (a topological order) reordered: a depth-first walk from each sink (an output, or a value the
    instructions after ks read), the last sink first, each operand visited before its user and the operand of
    the larger Sethi-Ullman need first; an instruction is written when the walk first reaches it.

    What it is for: gcc at -O2 does not reorder instructions before it allocates registers on x86, so the
    source order decides how many values are live at once. This order keeps operands close to their users:
    fewer values live across more than 16 statements than in casadi's order (hic_tau, LWR4+: 578 against 616)
    and 26-105 fewer x86 instructions per call in the AVX2 body (bench/README.md)."""
    inside = set(ks)
    need = _sethi_ullman(ks, ins, deps)
    read = {j for k in ks for j in deps[k]}
    sinks = [k for k in ks if k not in read][::-1]
    done: set[int] = set()
    out: list[int] = []
    for root in sinks + ks:  # ks: nothing is left out (every instruction reaches a sink, this is a guard)
        stack = [(root, False)]
        while stack:  # iterative: the walk is as deep as the graph (thousands of instructions)
            k, expanded = stack.pop()
            if k in done:
                continue
            if expanded:
                done.add(k)
                out.append(k)
                continue
            stack.append((k, True))
            operands = sorted(dict.fromkeys(j for j in deps[k] if j in inside and j not in done),
                              key=lambda j: -need[j])
            stack += [(j, False) for j in reversed(operands)]  # popped in need order, the largest first
    return out


def graph(f: ca.Function):
    """(ins, deps, atan2) of f's SX algorithm: each instruction's (op, inputs, outputs), the instructions whose
    values it reads, and the atan2 instructions (refused when one depends on another)."""
    n = f.n_instructions()
    ins = [(f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)) for k in range(n)]
    cur: dict[int, int] = {}  # work slot -> the instruction whose value it holds
    deps: list[list[int]] = []
    after_atan2 = [False] * n
    atan2 = []
    for k, (op, i_in, i_out) in enumerate(ins):
        d = [] if op in (ca.OP_INPUT, ca.OP_CONST) else [cur[w] for w in i_in]
        deps.append(d)
        after_atan2[k] = any(after_atan2[j] or ins[j][0] == ca.OP_ATAN2 for j in d)
        if op == ca.OP_ATAN2:
            if after_atan2[k]:
                raise ValueError(f"emit: {f.name()}: an atan2 depends on another (they are computed together)")
            atan2.append(k)
        elif op == ca.OP_COPYSIGN and len(set(d)) != 1:
            raise ValueError(f"emit: {f.name()}: copysign of two values has no C form here (copysign(x, x) is "
                             "hic_law.opaque, a copy)")
        elif op not in (_BIN.keys() | _UN.keys() | {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_COPYSIGN}):
            raise ValueError(f"emit: {f.name()}: operation {op} has no C form here")
        if op != ca.OP_OUTPUT:
            cur[i_out[0]] = k
    return ins, deps, atan2


def order(ins, deps, atan2, reorder: bool = True) -> list[int]:
    """The instructions in the order they are written, -1 standing for the atan2 batch: what the atan2
    arguments need, the batch, the rest; the two parts each in `schedule`'s order (reorder), or casadi's."""
    n = len(ins)
    needed, stack = set(), [j for k in atan2 for j in deps[k]]
    while stack:  # the instructions the atan2 arguments depend on
        j = stack.pop()
        if j not in needed:
            needed.add(j)
            stack += deps[j]
    keep = schedule if reorder else (lambda ks, ins, deps: ks)
    first = keep([k for k in range(n) if k in needed], ins, deps)
    done = set(first) | set(atan2)
    rest = keep([k for k in range(n) if k not in done], ins, deps)
    return first + ([-1] if atan2 else []) + rest


def body(f: ca.Function, reorder: bool | None = None, tail=None) -> list[str]:
    """The statements of f's body (after its head line), ending with `return 0;`. reorder: write it in
    `schedule`'s order; by default where f has an atan2 batch (hic_tau, forward_kinematics): on hic_tau it
    saves 26-105 x86 instructions per call and 1-3 % time, but approach_tau (no atan2) took 15 % more time in
    that order than in casadi's, at the same instruction count (gcc does not schedule before it allocates
    registers on x86, and the depth-first order puts dependent operations back to back).

    tail: a dense.Tail when f is the front of a public function (hic_tau): f's outputs go where the tail says
    (the public function's outputs, or the kernel's arrays), the public function's output pointers and the
    inputs the kernel reads are declared, and the kernel's statements follow the front's."""
    ins, deps, atan2 = graph(f)
    order_ = order(ins, deps, atan2, bool(atan2) if reorder is None else reorder)
    # copysign(x, x) (hic_law.opaque) is x itself: its uses are uses of x, and it writes no statement
    root: dict[int, int] = {}
    for k in order_:
        if k != -1 and ins[k][0] == ca.OP_COPYSIGN:
            root[k] = root.get(deps[k][0], deps[k][0])
    deps = [[root.get(j, j) for j in d] for d in deps]
    last: dict[int, int] = {}  # value -> position of its last use in `order_`
    for pos, k in enumerate(order_):
        for j in ([j for a in atan2 for j in deps[a]] if k == -1 else deps[k]):
            last[j] = pos

    # each value is named after a slot that is free when it is computed, as casadi names its work slots
    # (a slot is free once the last use of its value has passed): gcc allocates registers better from
    # casadi's few reused variables than from one variable per value (78 more spill moves in hic_tau)
    value: dict[int, str] = {}
    free: list[int] = []
    slots = 0

    def release(pos: int, used: list[int]) -> None:
        for j in set(used):
            if last.get(j) == pos and value.get(j, "").startswith("a"):
                free.append(int(value[j][1:]))

    def take() -> str:
        nonlocal slots
        if free:
            free.sort(reverse=True)
            return f"a{free.pop()}"
        slots += 1
        return f"a{slots - 1}"

    def statement(pos: int, k: int) -> list[str]:
        op, i_in, i_out = ins[k]
        d = deps[k]
        if op == ca.OP_CONST:
            value[k] = _literal(f.instruction_constant(k))
            return []
        if op == ca.OP_COPYSIGN:  # copysign(x, x) = x: hic_law.opaque, a barrier to casadi's simplifier only
            value[k] = value[root[k]]
            return []
        if op == ca.OP_OUTPUT:
            release(pos, d)
            outputs.add(i_out[0])
            target = f"r{i_out[0]}[{i_out[1]}]" if tail is None else tail.lvalues[i_out[0]][i_out[1]]
            return [f"  {target}={value[d[0]]};"]
        if op == ca.OP_INPUT:
            inputs.add(i_in[0])
            expr = f"x{i_in[0]}[{i_in[1]}]"
        elif op in _BIN:
            expr = _BIN[op].format(a=value[d[0]], b=value[d[1]])
        else:
            expr = _UN[op].format(a=value[d[0]])
        release(pos, d)
        value[k] = take()
        return [f"  {value[k]}={expr};"]

    inputs: set[int] = set()
    outputs: set[int] = set()
    out = []
    for pos, k in enumerate(order_):
        if k != -1:
            out += statement(pos, k)
            continue
        lanes = -(-len(atan2) // LANES) * LANES
        out.append(f"  casadi_real ty[{lanes}], tx[{lanes}], tt[{lanes}];")
        for j, a in enumerate(atan2):
            out.append(f"  ty[{j}]={value[deps[a][0]]}; tx[{j}]={value[deps[a][1]]};")
        release(pos, [j for a in atan2 for j in deps[a]])
        for j, a in enumerate(atan2):
            value[a] = f"tt[{j}]"
        out += [f"  ty[{j}]=0.; tx[{j}]=1.;  /* padding lane */" for j in range(len(atan2), lanes)]
        out.append(f"  for (i = 0; i < {lanes}; i += HICGEN_TRIG_LANES) hicgen_atan2(ty + i, tx + i, tt + i);")
    if tail is not None:
        inputs |= tail.inputs
        outputs = set(tail.res_nnz)
        out += tail.lines
    nnz_in = f.nnz_in
    nnz_out = f.nnz_out if tail is None else tail.res_nnz.__getitem__
    names = [f"a{i}" for i in range(slots)]
    decls = [f"  casadi_real {', '.join(names[i:i + 12])};" for i in range(0, len(names), 12)]
    # each input's pointer read once, a NULL one pointing at zeros (casadi's `arg[i] ? arg[i][j] : 0`): no
    # test and branch per entry read (~2 x86 instructions each, and the branches split the body into blocks)
    zeros = max((nnz_in(i) for i in inputs), default=0)
    decls += [f"  static const casadi_real zeros[{zeros}] = {{0}};"] if inputs else []
    decls += [f"  const casadi_real* x{i} = arg[{i}] ? arg[{i}] : zeros;" for i in sorted(inputs)]
    # each output's pointer read once, a NULL one pointing at a scratch array the results are dropped into
    sink = max((nnz_out(i) for i in outputs), default=0)
    decls += [f"  casadi_real sink[{sink}];"] if outputs else []
    decls += [f"  casadi_real* r{i} = res[{i}] ? res[{i}] : sink;" for i in sorted(outputs)]
    decls += tail.decls if tail is not None else []
    return decls + (["  int i;"] if atan2 else []) + out + ["  return 0;"]
