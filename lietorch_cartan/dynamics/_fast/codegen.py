"""C++ source for a scalar program: symbolic scalars record the unrolled recursion.

`Sym` overloads the arithmetic operators to append one statement per operation (with
hash-consing, so a repeated expression is emitted once); running an algorithm of
`algorithms` on Syms gives straight-line code over GCC vector-extension values of 64 bytes
(8 float64 or 16 float32 samples: one AVX-512 register, two AVX2 ones), which
`native` compiles into an XLA FFI kernel. Model constants are literals, so the compiler
sees the same folded program XLA would.
"""

from __future__ import annotations

import re

import numpy as np

from lietorch_cartan.dynamics._fast import trig


class Emitter:
    def __init__(self, dtype):
        self.dtype = np.dtype(dtype)
        self.lines: list[str] = []
        self.memo: dict[str, Sym] = {}
        self.count = 0

    def lit(self, x: float) -> str:
        if self.dtype == np.float32:
            return f"{float(np.float32(x))!r}f"
        return repr(float(x))

    def operand(self, x) -> str:
        return x.name if isinstance(x, Sym) else f"((V){{}} + {self.lit(x)})"

    def emit(self, expr: str) -> Sym:
        if expr in self.memo:
            return self.memo[expr]
        name = f"t{self.count}"
        self.count += 1
        self.lines.append(f"const V {name} = {expr};")
        self.memo[expr] = Sym(self, name)
        return self.memo[expr]

    def load(self, arg: int, row: int) -> Sym:
        return self.emit(f"ld(in{arg} + {row} * B + b)")

    def store(self, out: int, row: int, x) -> str:
        return f"st(out{out} + {row} * B + b, {self.operand(x)});"


class Sym:
    __slots__ = ("e", "name")

    def __init__(self, e: Emitter, name: str):
        self.e, self.name = e, name

    def _bin(self, op: str, a, b):
        if not all(isinstance(x, (Sym, float, int)) for x in (a, b)):
            return NotImplemented  # e.g. a Dual: its reflected operator takes over
        return self.e.emit(f"{self.e.operand(a)} {op} {self.e.operand(b)}")

    def __add__(self, o):
        return self._bin("+", self, o)

    def __radd__(self, o):
        return self._bin("+", o, self)

    def __sub__(self, o):
        return self._bin("-", self, o)

    def __rsub__(self, o):
        return self._bin("-", o, self)

    def __mul__(self, o):
        return self._bin("*", self, o)

    def __rmul__(self, o):
        return self._bin("*", o, self)

    def __truediv__(self, o):
        return self._bin("/", self, o)

    def __rtruediv__(self, o):
        return self._bin("/", o, self)

    def __neg__(self):
        return self.e.emit(f"-{self.name}")

    def sincos(self):
        sn = self.e.emit(f"sin_v({self.name})")
        c = self.e.emit(f"cos_v({self.name})")
        return sn, c


class Rows:
    """Row accessor of kernel input ``arg``: ``rows[i]`` loads row i of the current block."""

    def __init__(self, e: Emitter, arg: int, n: int):
        self.e, self.arg, self.shape = e, arg, (n,)

    def __getitem__(self, i: int) -> Sym:
        return self.e.load(self.arg, i)

    def __len__(self) -> int:
        return self.shape[0]


def trig_source(dtype) -> str:
    """sin_v/cos_v: `trig.sincos` (same constants, same operations) on vector values.
    Rounding by adding and subtracting 1.5·2^p, which GCC keeps without -ffast-math."""
    e = Emitter(dtype)
    sc, cc, pio2 = trig.constants(dtype)
    magic = 6755399441055744.0 if e.dtype == np.float64 else 12582912.0
    L = e.lit

    def horner(coeffs):
        acc = L(coeffs[0])
        for c in coeffs[1:]:
            acc = f"({acc}) * z + {L(c)}"
        return acc

    reduce = f"""
  const V M = (V){{}} + {L(magic)};
  const V n = (x * {L(2.0 / np.pi)} + M) - M;
  const V r = ((x - n * {L(pio2[0])}) - n * {L(pio2[1])}) - n * {L(pio2[2])};
  const V z = r * r;
  const V j = n - {L(4.0)} * (((n * {L(0.25)} - {L(0.375)}) + M) - M);
  const V s = r + r * z * ({horner(sc)});
  const V c = ({L(1.0)} - {L(0.5)} * z) + z * z * ({horner(cc)});
  const auto odd = (j == {L(1.0)}) | (j == {L(3.0)});"""
    return f"""
static inline V sin_v(V x) {{{reduce}
  const V v = odd ? c : s;
  return (j >= {L(2.0)}) ? -v : v;
}}
static inline V cos_v(V x) {{{reduce}
  const V v = odd ? s : c;
  return ((j == {L(1.0)}) | (j == {L(2.0)})) ? -v : v;
}}
"""


SEGMENT = 1500  # statements per function: GCC's register allocation is superlinear in it
_NAME = re.compile(r"\bt\d+\b")


def _schedule(lines: list[str], stores: list[str]) -> list[str]:
    """Statements in depth-first order from the stores (each store right after what it
    needs): values are then used soon after they are made, which keeps the register
    pressure of a many-output kernel low (Panda RNEA derivatives: 1.6 → 0.85 core-µs a sample in cache)."""
    where = {}
    for k, line in enumerate(lines):
        where[_NAME.findall(line)[0]] = k
    deps = [_NAME.findall(line)[1:] for line in lines]
    done = [False] * len(lines)
    out: list[str] = []
    for store in stores:
        stack = [(where[x], False) for x in reversed(_NAME.findall(store)) if x in where]
        while stack:
            k, expanded = stack.pop()
            if done[k]:
                continue
            if expanded:
                done[k] = True
                out.append(lines[k])
                continue
            stack.append((k, True))
            stack.extend((where[x], False) for x in reversed(deps[k]) if not done[where[x]])
        out.append(store)
    return out


def _segments(lines: list[str], size: int) -> tuple[list[str], int]:
    """Split straight-line statements into functions of about ``size`` statements; a value
    defined in one and used in a later one passes through the spill array ``sp``."""
    chunks = [lines[k:k + size] for k in range(0, len(lines), size)] or [[]]
    defined_in: dict[str, int] = {}
    uses: list[set[str]] = []
    for k, chunk in enumerate(chunks):
        used: set[str] = set()
        for line in chunk:
            names = _NAME.findall(line)
            if line.startswith("const V "):
                defined_in[names[0]] = k
                names = names[1:]
            used.update(names)
        uses.append(used)
    crossing = sorted({x for k, used in enumerate(uses) for x in used if defined_in[x] < k},
                      key=lambda x: int(x[1:]))
    slot = {x: i for i, x in enumerate(crossing)}
    out = []
    for k, chunk in enumerate(chunks):
        loads = [f"const V {x} = sp[{slot[x]}];" for x in sorted(uses[k] - {
            x for x in uses[k] if defined_in[x] == k}, key=lambda x: int(x[1:]))]
        saves = [f"sp[{slot[x]}] = {x};" for x in crossing if defined_in[x] == k]
        out.append("\n  ".join(loads + chunk + saves))
    return out, len(crossing)


FFI_HELPERS = r"""
// XLA FFI on its C API: the metadata stage, and work split over XLA's intra-op pool.
constexpr int64_t MAX_THREADS = 64;
static bool ffi_execute(XLA_FFI_CallFrame* cf) {  // false: a metadata or non-execute stage
  if (cf->extension_start && cf->extension_start->type == XLA_FFI_Extension_Metadata) {
    XLA_FFI_Metadata* md = ((XLA_FFI_Metadata_Extension*)cf->extension_start)->metadata;
    md->api_version = XLA_FFI_Api_Version{XLA_FFI_Api_Version_STRUCT_SIZE, nullptr,
                                          XLA_FFI_API_MAJOR, XLA_FFI_API_MINOR};
    md->traits = 0;
    md->state_type_id = XLA_FFI_UNKNOWN_TYPE_ID;
    return false;
  }
  return cf->stage == XLA_FFI_ExecutionStage_EXECUTE;
}
static int64_t ffi_threads(XLA_FFI_CallFrame* cf, int64_t work_items) {
  int64_t nt = 1;
  XLA_FFI_ThreadPool_NumThreads_Args na{XLA_FFI_ThreadPool_NumThreads_Args_STRUCT_SIZE, nullptr,
                                        cf->ctx, &nt};
  if (XLA_FFI_Error* err = cf->api->XLA_FFI_ThreadPool_NumThreads(&na)) {
    XLA_FFI_Error_Destroy_Args da{XLA_FFI_Error_Destroy_Args_STRUCT_SIZE, nullptr, err};
    cf->api->XLA_FFI_Error_Destroy(&da);
    nt = 1;
  }
  if (nt > MAX_THREADS) nt = MAX_THREADS;
  if (nt > work_items) nt = work_items;
  return nt < 1 ? 1 : nt;
}
template <class U> static const U* ffi_arg(XLA_FFI_CallFrame* cf, int k) {
  return (const U*)((XLA_FFI_Buffer*)cf->args.args[k])->data;
}
template <class U> static U* ffi_ret(XLA_FFI_CallFrame* cf, int k) {
  return (U*)((XLA_FFI_Buffer*)cf->rets.rets[k])->data;
}
// The product of argument k's dimensions but its last ``core`` (the problems of a batch).
static int64_t ffi_batch(XLA_FFI_CallFrame* cf, int k, int core) {
  const XLA_FFI_Buffer* b = (const XLA_FFI_Buffer*)cf->args.args[k];
  int64_t n = 1;
  for (int64_t d = 0; d < b->rank - core; ++d) n *= b->dims[d];
  return n;
}
// Splits ``items`` work items into nt parts, part t = make(items·t/nt, items·(t+1)/nt,
// pending) (nullptr for part 0), and runs fn on each: parts 1… are offered to the pool, part 0
// runs here, then this thread runs every offered part that no pool thread has started (a
// claim flag per part), and waits only for parts already running. So a pool whose threads
// are all busy (two programs executing at once, each in such a wait) cannot deadlock it.
// The parts and flags live on the heap until the last offered task has looked at them; fn
// decrements *pending, when it has one, as it finishes.
template <class Part> struct SplitState {
  std::atomic<int64_t> pending{0}, refs{0};
  std::atomic<bool> claimed[MAX_THREADS];
  Part parts[MAX_THREADS];
  void (*fn)(void*);
};
template <class Part> struct SplitTask { SplitState<Part>* state; int64_t t; };
template <class Part> static void split_release(SplitState<Part>* s) {
  if (s->refs.fetch_sub(1) == 1) delete s;
}
template <class Part> static void split_task(void* data) {
  SplitTask<Part>* task = (SplitTask<Part>*)data;
  SplitState<Part>* s = task->state;
  if (!s->claimed[task->t].exchange(true)) s->fn(&s->parts[task->t]);
  split_release(s);
  delete task;
}
template <class Part, class Make>
static void ffi_split(XLA_FFI_CallFrame* cf, void (*fn)(void*), int64_t items, int64_t nt,
                      Make make) {
  if (nt <= 1) {  // one part: here, nothing shared
    Part part = make(0, items, nullptr);
    fn(&part);
    return;
  }
  SplitState<Part>* s = new SplitState<Part>;
  s->fn = fn;
  s->pending.store(nt - 1);
  s->refs.store(nt);  // this thread and the nt − 1 offered tasks
  for (int64_t t = 0; t < nt; ++t) {
    s->parts[t] = make(items * t / nt, items * (t + 1) / nt, t ? &s->pending : nullptr);
    s->claimed[t].store(t == 0);
  }
  for (int64_t t = 1; t < nt; ++t) {
    SplitTask<Part>* task = new SplitTask<Part>{s, t};
    XLA_FFI_ThreadPool_Schedule_Args sa{XLA_FFI_ThreadPool_Schedule_Args_STRUCT_SIZE, nullptr,
                                        cf->ctx, split_task<Part>, task};
    if (XLA_FFI_Error* err = cf->api->XLA_FFI_ThreadPool_Schedule(&sa)) {
      XLA_FFI_Error_Destroy_Args da{XLA_FFI_Error_Destroy_Args_STRUCT_SIZE, nullptr, err};
      cf->api->XLA_FFI_Error_Destroy(&da);
      split_task<Part>(task);  // the pool refused it: run it here
    }
  }
  fn(&s->parts[0]);
  for (int64_t t = 1; t < nt; ++t)
    if (!s->claimed[t].exchange(true)) fn(&s->parts[t]);
  while (s->pending.load() > 0) std::this_thread::yield();
  split_release(s);
}
"""


def c_type(dtype) -> str:
    """The C++ type of a float32 / float64 dtype."""
    return "float" if np.dtype(dtype) == np.float32 else "double"


def fill_template(template: str, dtype, **fields) -> str:
    """A hand-written kernel's source: ``template`` with @FFI@ the shared FFI prelude
    (`FFI_HELPERS`), @T@ the C++ type of ``dtype`` and each @NAME@ the ``fields`` value."""
    out = template.replace("@FFI@", FFI_HELPERS).replace("@T@", c_type(dtype))
    for name, value in fields.items():
        out = out.replace(f"@{name}@", str(value))
    return out


def block_source(program, tree, dtype, lanes: int | None = None
                 ) -> tuple[str, int, list[int], list[int]]:
    """The C++ of ``program`` on ``tree`` for one block of W samples, without a kernel
    around it: typedefs ``T`` (the dtype), ``V`` (a vector of W lanes: ``lanes``, default
    64 / sizeof(T), one AVX-512 register; 1 for one sample at the least latency),
    ``ld``/``st``, ``sin_v``/``cos_v``, and ``block(in0…, out0…, B, b)`` on row-major
    buffers (row r of input k at ``ink + r * B + b``); with its statement count and the
    rows per input and per output."""
    e = Emitter(dtype)
    ins = [Rows(e, k, r) for k, r in enumerate(program.in_rows(tree))]
    outs = program.build(tree, *ins)
    stores = []
    for k, (rows, shape) in enumerate(zip(outs, program.out_shapes(tree))):
        order = range(len(rows))
        if len(shape) == 2:  # Jacobians column by column: one direction's tangents together
            order = [i * shape[1] + j for j in range(shape[1]) for i in range(shape[0])]
        stores += [e.store(k, r, rows[r]) for r in order]
    n_in, n_out = len(ins), len(outs)
    ctype = c_type(e.dtype)
    args = ", ".join([f"const T* __restrict in{k}" for k in range(n_in)]
                     + [f"T* __restrict out{k}" for k in range(n_out)])
    names = ", ".join([f"in{k}" for k in range(n_in)] + [f"out{k}" for k in range(n_out)])
    segments, n_spill = _segments(_schedule(e.lines, stores), SEGMENT)
    seg_functions = "".join(
        f"\nstatic __attribute__((noinline)) void seg{k}({args}, int64_t B, int64_t b, "
        f"V* __restrict sp) {{\n  {seg}\n}}" for k, seg in enumerate(segments))
    seg_calls = " ".join(f"seg{k}({names}, B, b, sp);" for k in range(len(segments)))
    width = 64 if lanes is None else lanes * e.dtype.itemsize
    src = f"""typedef {ctype} T;
typedef T V __attribute__((vector_size({width})));
constexpr int W = {width} / sizeof(T);
static inline V ld(const T* p) {{ V v; std::memcpy(&v, p, sizeof(V)); return v; }}
static inline void st(T* p, V v) {{ std::memcpy(p, &v, sizeof(V)); }}
{trig_source(dtype)}
{seg_functions}
static inline void block({args}, int64_t B, int64_t b) {{
  static thread_local V* sp = nullptr;  // values live across segments
  if (!sp) sp = (V*)aligned_alloc(64, sizeof(V) * {max(n_spill, 1)});
  {seg_calls}
}}
"""
    return src, e.count, program.in_rows(tree), [len(o) for o in outs]


def kernel_source(program, tree, dtype, name: str) -> tuple[str, int]:
    """The C++ translation unit of ``program`` (see `programs.Program`) on ``tree``, and its
    statement count (a cost estimate)."""
    block, count, in_rows, out_rows = block_source(program, tree, dtype)
    n_in, n_out = len(in_rows), len(out_rows)
    args = ", ".join([f"const T* __restrict in{k}" for k in range(n_in)]
                     + [f"T* __restrict out{k}" for k in range(n_out)])
    names = ", ".join([f"in{k}" for k in range(n_in)] + [f"out{k}" for k in range(n_out)])
    R_in = [max(r, 1) for r in in_rows]
    R_out = [max(r, 1) for r in out_rows]
    pack_in = "\n    ".join(
        f"for (int l = 0; l < W; ++l) {{ const T* s = in{k} + (b0 + (l < rem ? l : rem - 1)) * {in_rows[k]}; "
        f"for (int r = 0; r < {in_rows[k]}; ++r) p.in{k}[r * W + l] = s[r]; }}"
        for k in range(n_in))
    unpack = "\n    ".join(
        f"for (int l = 0; l < rem; ++l) {{ T* d = out{k} + (b0 + l) * {out_rows[k]}; "
        f"for (int r = 0; r < {out_rows[k]}; ++r) d[r] = p.out{k}[r * W + l]; }}"
        for k in range(n_out))
    buffers = " ".join([f"T* in{k};" for k in range(n_in)] + [f"T* out{k};" for k in range(n_out)])
    alloc = "\n    ".join(
        [f"p.in{k} = (T*)aligned_alloc(64, sizeof(T) * W * {R_in[k]});" for k in range(n_in)]
        + [f"p.out{k} = (T*)aligned_alloc(64, sizeof(T) * W * {R_out[k]});" for k in range(n_out)])
    pnames = ", ".join([f"p.in{k}" for k in range(n_in)] + [f"p.out{k}" for k in range(n_out)])
    unpack_ptrs = "\n  ".join(
        [f"const T* in{k} = ffi_arg<T>(cf, {k});" for k in range(n_in)]
        + [f"T* out{k} = ffi_ret<T>(cf, {k});" for k in range(n_out)])
    src = f"""// generated by lietorch_cartan.dynamics._fast.codegen: {program.name}
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <thread>
#include "xla/ffi/api/c_api.h"
{FFI_HELPERS}
{block}
// Samples are batch-major (sample s, row r at s * rows + r); each block of W samples is
// packed row-major into per-thread buffers, computed, and unpacked (the tail: padded with
// its last sample).
struct Packed {{ {buffers} }};
static void samples({args}, int64_t b0, int rem) {{
  static thread_local Packed p{{}};
  if (!p.in0) {{
    {alloc}
  }}
  {pack_in}
  block({pnames}, W, 0);
  {unpack}
}}
struct Range {{ {" ".join(f"const T* in{k};" for k in range(n_in))} {" ".join(f"T* out{k};" for k in range(n_out))}
  int64_t k0, k1; std::atomic<int64_t>* pending; }};
static void blocks(void* data) {{
  const Range& r = *(const Range*)data;
  for (int64_t k = r.k0; k < r.k1; ++k) samples({", ".join(f"r.{x}" for x in names.split(", "))}, k * W, W);
  if (r.pending) r.pending->fetch_sub(1);
}}
static int64_t env_int(const char* name, int64_t fallback) {{
  const char* v = std::getenv(name);
  return v && *v ? std::strtoll(v, nullptr, 10) : fallback;
}}
// XLA FFI handler on the C API (the C++ wrapper header would triple the build time).
extern "C" XLA_FFI_Error* {name}(XLA_FFI_CallFrame* cf) {{
  if (!ffi_execute(cf)) return nullptr;
  {unpack_ptrs}
  const XLA_FFI_Buffer* a0 = (const XLA_FFI_Buffer*)cf->args.args[0];
  int64_t B = 1;
  for (int64_t d = 0; d < a0->rank; ++d) B *= a0->dims[d];
  B /= {in_rows[0]};  // the number of samples
  const int64_t nblk = B / W;
  // LIETORCH_CARTAN_NATIVE_THREADS / _MIN_WORK override the pool size and the work
  // (samples × statements) below which one thread runs (tests of the threaded path).
  static const int64_t forced = env_int("LIETORCH_CARTAN_NATIVE_THREADS", 0);
  static const int64_t min_work = env_int("LIETORCH_CARTAN_NATIVE_MIN_WORK", 2000000);
  int64_t nt = forced > 0 ? std::min(std::min(forced, MAX_THREADS), std::max(nblk, int64_t(1)))
                          : ffi_threads(cf, nblk);
  if (nblk * W * {max(count, 1)} < min_work) nt = 1;
  ffi_split<Range>(cf, blocks, nblk, nt, [&](int64_t k0, int64_t k1,
                                             std::atomic<int64_t>* pending) {{
    return Range{{{names}, k0, k1, pending}};
  }});
  const int64_t b0 = nblk * W;
  if (B > b0) samples({names}, b0, (int)(B - b0));
  return nullptr;
}}
"""
    return src, count
