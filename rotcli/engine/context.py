"""An OpenCL context + queue on one device, with its precision settled.

:func:`get_context` keeps one :class:`DeviceContext` per (device, precision) for the
process, so repeated conversions reuse the context, the built programs and the kernels.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import RotcliError
from .device import Choice
from .program import DEFAULT_VECTOR_WIDTH, get_program, is_cached, KernelBuildError
from .widths import widest_sound

LOCAL_SIZE = 256


class ProgramRef(NamedTuple):
    """One program of a context, as :meth:`DeviceContext.kernel` builds it: the job that
    uses it and ``rotcli devices --build`` name it the same way."""
    source: str        # kernels/NAME
    kernel: str        # a kernel of it
    vector_width: int | None  # rows per work-item (None: the context's default)
    defines: tuple = ()
    label: str | None = None


class DeviceContext:
    def __init__(self, choice: Choice, precision: str):
        import pyopencl as cl

        self.cl = cl
        self.choice = choice
        self.precision = precision
        self.dtype = np.dtype(np.float64 if precision == "double" else np.float32)
        try:
            self.context = cl.Context([choice.device])
            self.queue = cl.CommandQueue(self.context)
        except cl.Error as exc:
            raise RotcliError(f"cannot open OpenCL device {choice.label}: {exc}") from None
        dev = choice.device
        # PoCL compiles with clang: there the LLVM square root keeps one-row-per-item
        # kernels vectorisable (see kernels/rotmath.h)
        self.clang_sqrt = "portable computing language" in choice.info.platform.lower()
        # and on a CPU there, software prefetch of the rows ahead and non-temporal stores
        # of quaternion and matrix rows (kernels/convert.cl)
        self.nontemporal = self.clang_sqrt and _is_cpu(dev, cl)
        self.defines = ("-DROTCLI_PREFETCH=8", "-DROTCLI_NT") if self.nontemporal else ()
        self.max_alloc = int(dev.max_mem_alloc_size)
        self.local_size = max(1, min(LOCAL_SIZE, int(dev.max_work_group_size)))
        # Rows per work-item of the conversion kernels: one native SIMD register of
        # lanes (PoCL on AVX2: 4 doubles, 8 floats), measured fastest there; wider
        # vectors spill.  GPUs report 1.
        native = _query(dev, "native_vector_width_double" if precision == "double" else "native_vector_width_float", 1)
        self.convert_vector_width = _pow2_width(native)
        # Rows per work-item of the resampling kernels: 8 doubles / 16 floats on PoCL's
        # CPU device (measured there: PoCL vectorises sin/atan2 only inside vector
        # types); elsewhere the device's native width, as for conversions (GPUs: 1 row
        # per work-item, SIMT vectorises across work-items; wide private vectors only
        # cost registers there).  Oclgrind 21.10 also computes vector masks wrongly (the
        # `!` of a vector comparison, tests/test_oclgrind.py), which gave issue 34's
        # garbage with 8 rows per work-item.
        self.vector_width = DEFAULT_VECTOR_WIDTH[precision] if self.nontemporal else self.convert_vector_width
        # Widths whose vectors the driver's built-ins get wrong (PoCL 3.0 on an AVX-512
        # CPU its LLVM does not know: double8 and float16 came back as garbage) are never
        # used: a probe kernel decides, once per machine (engine/widths.py)
        cvw = self.convert_vector_width
        want = max(2 * cvw if cvw > 1 and precision == "double" else cvw, self.vector_width)
        self.sound_width = widest_sound(self.context, precision, want)
        self.convert_vector_width = min(cvw, self.sound_width)
        self.vector_width = min(self.vector_width, self.sound_width)
        # Memory shared with the host (PoCL on the CPU): zero-copy USE_HOST_PTR buffers.
        # A discrete GPU (and Oclgrind) reports False: device buffers and explicit copies.
        self.unified = bool(_query(dev, "host_unified_memory", False))
        self.on_build = None  # called with a note before a program is compiled from source
        self._kernels: dict = {}
        self._typed: set = set()
        self.plans: dict = {}  # per conversion: see engine/convert.py, _plan
        self._by_program: dict = {}  # id(program) -> {kernel name: kernel}
        self._programs_held: list = []
        self._pending: dict = {}  # id(queue) -> events of copies not yet waited for
        self._second_queue = None  # the other queue of double buffering (Pipeline)
        # Rows per piece of a call on a device with its own memory: pieces are copied
        # and computed on two queues in turn (Pipeline); 2**18 rows, 8 MiB of double
        # quaternions, a piece (not measured: no GPU was available)
        self.transfer_rows = 1 << 18

    def computes_width(self, width: int) -> bool:
        """Whether this device's built-ins get vectors of ``width`` rows right (the probe of
        engine/widths.py): for a kernel whose source fixes its lanes (kernels/clean.cl's
        window_means: four), which must not run where that width is unsound."""
        return width <= self.sound_width or widest_sound(self.context, self.precision, width) >= width

    def kernel(self, program_name: str, kernel_name: str, vector_width: int | None = None,
               defines: tuple = (), label: str | None = None):
        """A kernel of ``program_name`` built with ``vector_width`` rows per work-item
        (default: this context's vector width) and extra ``-D`` options; ``label`` names
        it in the note of a first build."""
        vw = self.vector_width if vector_width is None else vector_width
        key = (program_name, kernel_name, vw, tuple(defines))
        k = self._kernels.get(key)
        if k is None:
            prog = get_program(self.context, program_name, self.precision, vw, self.clang_sqrt,
                               tuple(defines) + self.defines, notify=self.on_build,
                               label=label or program_name, device_label=self.choice.label)
            try:
                k = self._kernels_of(prog)[kernel_name]
            except (KeyError, self.cl.Error) as exc:
                # a program without its kernels: a damaged driver cache (PoCL: a cut-short
                # program.bc in a POCL_CACHE_DIR rotcli does not check)

                raise KernelBuildError(
                    f"kernels/{program_name} ({self.precision}) built without its kernel {kernel_name} "
                    f"({exc}); the driver's cache may be damaged (POCL_CACHE_DIR)") from None
            self._kernels[key] = k
        return k

    def kernel_of(self, ref: ProgramRef):
        """:meth:`kernel` for a :class:`ProgramRef`."""
        return self.kernel(ref.source, ref.kernel, ref.vector_width, ref.defines, ref.label)

    def is_cached(self, ref: ProgramRef) -> bool:
        """Whether ``ref``'s program is built or in the binary cache (no build)."""
        vw = self.vector_width if ref.vector_width is None else ref.vector_width
        return is_cached(self.context, ref.source, self.precision, vw, self.clang_sqrt,
                         tuple(ref.defines) + self.defines)

    def _kernels_of(self, prog) -> dict:
        """{name: kernel} of ``prog``, from the program's list of kernels (once per
        program): pyopencl's ``prog.name`` first asks a program loaded from a binary for
        a kernel called '_source' (CL_INVALID_KERNEL_NAME under OCLGRIND_CHECK_API=1)."""
        found = self._by_program.get(id(prog))
        if found is None:
            found = self._by_program[id(prog)] = {k.function_name: k for k in prog.all_kernels()}
            self._programs_held.append(prog)  # ids stay unique while the program lives
        return found

    def launch(self, kern, global_size: int, *args, queue=None):
        """Enqueue ``kern`` over ``global_size`` work-items with ``args`` (on ``queue``,
        default this context's queue).

        NumPy scalars are packed by their dtype, declared once per kernel: pyopencl's
        untyped path took 12 us an argument on PoCL (a quarter of a 1e6-row conversion's
        fixed cost), the typed one 0.2 us."""
        if id(kern) not in self._typed:
            kern.set_scalar_arg_dtypes([a.dtype if isinstance(a, np.generic) else None for a in args])
            self._typed.add(id(kern))  # kernels stay in self._kernels: ids are not reused
        return kern(queue or self.queue, (global_size,), (self.local_size,), *args)

    def global_size(self, items: int) -> int:
        ls = self.local_size
        return max(ls, -(-items // ls) * ls)

    # Buffers.  Where the device shares memory with the host (PoCL on the CPU), zero-copy
    # USE_HOST_PTR buffers: the device reads and writes the arrays themselves, and a map
    # makes the results visible (measured fastest there).  Elsewhere (a discrete GPU,
    # Oclgrind) device buffers with explicit copies: a host-pointer buffer there is a
    # driver-made copy of unknown cost, and Oclgrind 21.10 treats its contents as
    # uninitialised.  The copies are queued without waiting; the events (which keep the
    # host arrays alive) are held until the queue is finished.
    def in_buffer(self, arr: np.ndarray, queue=None):
        cl = self.cl
        mf = cl.mem_flags
        if arr.nbytes == 0:
            arr = np.zeros(1, dtype=arr.dtype)
        if self.unified:
            return cl.Buffer(self.context, mf.READ_ONLY | mf.USE_HOST_PTR, hostbuf=arr)
        queue = queue or self.queue
        buf = cl.Buffer(self.context, mf.READ_ONLY, arr.nbytes)
        self._hold(queue, cl.enqueue_copy(queue, buf, np.ascontiguousarray(arr), is_blocking=False))
        return buf

    def out_buffer(self, arr: np.ndarray):
        cl = self.cl
        mf = cl.mem_flags
        if arr.nbytes == 0:
            arr = np.zeros(1, dtype=arr.dtype)
        if self.unified:
            return cl.Buffer(self.context, mf.READ_WRITE | mf.USE_HOST_PTR, hostbuf=arr)
        return cl.Buffer(self.context, mf.READ_WRITE, arr.nbytes)

    def read_back(self, buf, arr: np.ndarray, *more, queue=None, wait: bool = True):
        """Make ``arr`` hold the device's results in ``buf``; ``more``: further (buffer,
        array) pairs.  Zero-copy buffers: the maps are queued together and waited for
        once (each blocking map was a round trip to PoCL's threads of ~30 us).  Device
        buffers: copies into the arrays, waited for unless ``wait`` is False (then
        :meth:`finish` on ``queue`` before the arrays are read)."""
        cl = self.cl
        queue = queue or self.queue
        pairs = [(b, a) for b, a in ((buf, arr),) + more if a.nbytes]
        if not self.unified:
            for b, a in pairs:
                self._hold(queue, cl.enqueue_copy(queue, a, b, is_blocking=False))
            if wait:
                self.finish(queue)
            return
        maps = []
        for b, a in pairs:
            mapped, _ev = cl.enqueue_map_buffer(
                queue, b, cl.map_flags.READ, 0, a.shape, a.dtype, is_blocking=False
            )
            maps.append(mapped)
        queue.finish()
        for mapped in maps:
            mapped.base.release()

    def _hold(self, queue, event) -> None:
        self._pending.setdefault(id(queue), []).append(event)

    def finish(self, queue=None) -> None:
        queue = queue or self.queue
        queue.finish()
        self._pending.pop(id(queue), None)

    def pipeline(self) -> "Pipeline":
        """Queues for a loop over pieces (see :class:`Pipeline`)."""
        if not self.unified and self._second_queue is None:
            self._second_queue = self.cl.CommandQueue(self.context)
        return Pipeline(self)


class Pipeline:
    """Double buffering over the pieces of a large call on a device with its own memory:
    piece i's copies in, kernel and copies out go on queue i % 2 without waiting, and
    the host waits for a queue only before reusing it, so one piece's transfers overlap
    the other's kernel (on a GPU with a copy engine).  With host-shared memory there is
    one queue and every piece is waited for, as before.  Results are in the host arrays
    after :meth:`drain`."""

    def __init__(self, ctx: DeviceContext):
        self.ctx = ctx
        self.queues = [ctx.queue] if ctx.unified else [ctx.queue, ctx._second_queue]
        self.i = 0
        self.used: set = set()

    def next(self):
        """The queue for the next piece (its previous piece waited for first)."""
        q = self.queues[self.i % len(self.queues)]
        self.i += 1
        if id(q) in self.used:
            self.ctx.finish(q)
        self.used.add(id(q))
        return q

    @property
    def wait(self) -> bool:
        """Whether read_back waits for each piece (only where there is one queue)."""
        return len(self.queues) == 1

    def drain(self) -> None:
        for q in self.queues:
            self.ctx.finish(q)


def _is_cpu(dev, cl) -> bool:
    """A CPU device: the CPU type bit without the GPU one (Oclgrind reports every type)."""
    try:
        t = int(dev.type)
        return bool(t & int(cl.device_type.CPU)) and not t & int(cl.device_type.GPU)
    except (cl.Error, TypeError, ValueError, AttributeError):
        return False


def _query(dev, name: str, absent):
    """``dev.<name>``, or ``absent`` where the device answers the query with an error."""
    try:
        return getattr(dev, name)
    except Exception:  # pyopencl.Error (CL_INVALID_VALUE on an older device), AttributeError
        return absent


def _pow2_width(native) -> int:
    """The largest OpenCL vector width (1, 2, 4, 8, 16) not above ``native``."""
    try:
        native = int(native)
    except (TypeError, ValueError):
        return 1
    w = 1
    while w * 2 <= min(native, 16):
        w *= 2
    return w


_contexts: dict = {}


def get_context(choice: Choice, precision: str) -> DeviceContext:
    key = (choice.info.index if choice.info else None, choice.info.name if choice.info else None, precision)
    ctx = _contexts.get(key)
    if ctx is None:
        ctx = DeviceContext(choice, precision)
        _contexts[key] = ctx
    return ctx
