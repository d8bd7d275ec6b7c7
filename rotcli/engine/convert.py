"""Dispatch of the fused conversion kernel (kernels/convert.cl) in chunks."""

from __future__ import annotations

import numpy as np

from ..errors import RotcliError
from ..specs import Spec, parse_spec
from .context import DeviceContext, ProgramRef


def _spec_args(spec: Spec, positive: bool = False):
    flag = 0
    a = (0, 0, 0)
    if spec.kind == "quat":
        flag = 1 if spec.layout == "xyzw" else 0
        if positive:
            flag |= 2
    elif spec.kind == "matrix":
        flag = 1 if spec.layout == "col" else 0
    elif spec.kind == "euler":
        flag = 1 if spec.extrinsic else 0
        a = spec.euler_axes
    return flag, a


# Kinds whose conversion is long chains of dependent arithmetic (atan2, sin/cos, the
# series of rotation vectors, Gram-Schmidt): two registers of rows per work-item give
# the core independent work to overlap.
_LONG_CHAINS_IN = frozenset({"euler", "axisangle", "rotvec", "6d"})
_LONG_CHAINS_OUT = frozenset({"euler", "axisangle", "rotvec"})


def rows_per_item(ctx: DeviceContext, src: Spec, dst: Spec) -> int:
    """Rows per work-item: one native SIMD register of lanes (4 doubles / 8 floats with
    AVX2; 1 on GPUs), or two registers' worth in double where the conversion is long
    dependency chains.  Measured on PoCL, 2-core EPYC, 1e6 rows, 4 -> 8 rows: quat->euler
    8.8 -> 7.9 ms, euler->quat 8.4 -> 7.2, rotvec->quat 3.9 -> 2.8, quat->rotvec 5.9 ->
    4.9, axisangle->quat 5.3 -> 4.1, 6d->quat 7.5 -> 7.1; and the other way for plain
    arithmetic: quat->mrp 2.1 -> 2.5, quat->matrix 4.1 -> 4.5, matrix->quat 5.5 -> 5.8."""
    vw = ctx.convert_vector_width
    if vw > 1 and ctx.precision == "double" and (src.kind in _LONG_CHAINS_IN or dst.kind in _LONG_CHAINS_OUT):
        return min(2 * vw, getattr(ctx, "sound_width", 2 * vw))
    return vw


# Non-temporal stores (kernels/convert.cl, NT_STORES): only for output rows of 4 or 9
# columns (quaternions, matrices: where they were measured to help) in double, into
# 32-byte aligned memory, and not where the output trails an input of the same width by
# less than this many bytes modulo the 4 KiB page (4K aliasing: measured twice as slow
# there).
_NT_ALIAS_BYTES = 512


def use_nontemporal(ctx: DeviceContext, a: np.ndarray, out: np.ndarray) -> bool:
    """Whether the kernel may write ``out`` (rows of ``a`` converted) with non-temporal
    stores: see _NT_ALIAS_BYTES."""
    if not getattr(ctx, "nontemporal", False) or ctx.precision != "double" or out.shape[1] not in (4, 9):
        return False
    if ctx.convert_vector_width < 4 or out.ctypes.data % 32:
        return False
    if a.shape[1] == out.shape[1] and (out.ctypes.data - a.ctypes.data) % 4096 < _NT_ALIAS_BYTES:
        return False
    return True


def alloc_out(a: np.ndarray, k_out: int, dtype) -> np.ndarray:
    """An uninitialised (n, k_out) output for the rows of ``a``: 64-byte aligned, and for
    an input of the same width half a page away from it modulo 4 KiB (see
    use_nontemporal), so that the non-temporal stores apply."""
    n = a.shape[0]
    itemsize = np.dtype(dtype).itemsize
    raw = np.empty(n * k_out * itemsize + 4096 + 64, dtype=np.uint8)
    addr = raw.ctypes.data
    target = (a.ctypes.data + 2048) % 4096 if a.shape[1] == k_out else 0
    off = (target - addr) % 4096
    off += (-(addr + off)) % 64  # 64-byte aligned (same width: 2048-2111 B past the input)
    return raw[off:off + n * k_out * itemsize].view(dtype).reshape(n, k_out)


_NO_FRAME = {}


def _no_frame_args(dtype) -> tuple:
    """The kernel's FRAME_PARAMS (kernels/convert.cl) when there is no frame: the flag 0,
    then an unused identity matrix (rotcli/frames: Frame.kernel_args)."""
    key = np.dtype(dtype)
    args = _NO_FRAME.get(key)
    if args is None:
        args = _NO_FRAME[key] = (np.int32(0),) + tuple(key.type(v) for v in np.eye(4).reshape(16))
    return args


def _is_oom(exc) -> bool:
    text = str(exc).upper()
    return any(s in text for s in ("MEM_OBJECT_ALLOCATION_FAILURE", "OUT_OF_RESOURCES", "OUT_OF_HOST_MEMORY"))


def conversion_program(ctx: DeviceContext, src: Spec, dst: Spec) -> ProgramRef:
    """The program of the conversion src -> dst (one per pair of kinds)."""
    return ProgramRef("convert.cl", f"convert_{src.code}_{dst.code}", rows_per_item(ctx, src, dst),
                      (f"-DONLY_IN={src.code}", f"-DONLY_OUT={dst.code}"), f"{src.kind}->{dst.kind}")


def relative_program(ctx: DeviceContext, dst: Spec) -> ProgramRef:
    """The program of the --relative-to pass into ``dst`` (one per output kind)."""
    return ProgramRef("convert.cl", f"convert_rel_{dst.code}", rows_per_item(ctx, parse_spec("quat"), dst),
                      (f"-DONLY_REL_OUT={dst.code}",), f"relative quat->{dst.kind}")


def _plan(ctx: DeviceContext, src: Spec, dst: Spec, positive: bool):
    """(kernel, rows per work-item, the scalar arguments between n and nt) of a
    conversion, made once per context.  Making them on every call cost 35 us of a
    1e6-row quat->mrp call (1.94 -> 1.90 ms; the kernel's stream of rows leaves the
    interpreter's data cold in the caches) and 13 us of a 1e4-row one (0.124 -> 0.111)."""
    key = (src, dst, positive)
    plan = ctx.plans.get(key)
    if plan is None:
        prog = conversion_program(ctx, src, dst)
        vw = prog.vector_width
        kern = ctx.kernel_of(prog)
        in_flag, in_a = _spec_args(src)
        out_flag, out_a = _spec_args(dst, positive)
        real = ctx.dtype.type
        consts = (np.int32(in_flag), np.int32(in_a[0]), np.int32(in_a[1]), np.int32(in_a[2]),
                  real(src.angle_scale), np.int32(out_flag), np.int32(out_a[0]),
                  np.int32(out_a[1]), np.int32(out_a[2]), real(1.0 / dst.angle_scale))
        plan = ctx.plans[key] = (kern, vw, consts)
    return plan


def _plan_relative(ctx: DeviceContext, dst: Spec, positive: bool):
    """(kernel, rows per work-item, the scalar arguments between n and nt) of the
    --relative-to pass (kernels/convert.cl, convert_rel_OUT: quaternions of a group and of
    its reference in, r^-1 q in ``dst`` out): one program per output kind, built only
    when --relative-to is used."""
    key = ("relative", dst, positive)
    plan = ctx.plans.get(key)
    if plan is None:
        prog = relative_program(ctx, dst)
        vw = prog.vector_width
        kern = ctx.kernel_of(prog)
        out_flag, out_a = _spec_args(dst, positive)
        consts = (np.int32(out_flag), np.int32(out_a[0]), np.int32(out_a[1]), np.int32(out_a[2]),
                  ctx.dtype.type(1.0 / dst.angle_scale))
        plan = ctx.plans[key] = (kern, vw, consts)
    return plan


def convert_cl(
    ctx: DeviceContext,
    a: np.ndarray,
    src: Spec,
    dst: Spec,
    positive: bool = False,
    out: np.ndarray | None = None,
    status: np.ndarray | None = None,
    frame=None,
    ref: np.ndarray | None = None,
):
    """Run the fused kernel over (n, src.ncols) values; returns (values, status).

    ``frame``: a :class:`rotcli.frames.Frame` applied between the input and output
    stages (its 4x4 matrix goes in as kernel arguments: the same program, one pass).
    ``ref``: (n, 4) unit quaternions (wxyz) of a --relative-to reference; ``a`` must then
    be unit quaternions (wxyz) too, and each row is written as ref^-1 a (then the frame).

    ``a`` is cast to the context's dtype and made C-contiguous (a Fortran-ordered array
    handed to a USE_HOST_PTR buffer would be read wrongly).  ``out``/``status`` may be
    given to reuse buffers across chunks.  Runs in pieces no larger than the device's
    largest allocation, and halves the piece when the device runs out of memory.
    """
    cl = ctx.cl
    a = np.ascontiguousarray(a, dtype=ctx.dtype)
    if a.ndim != 2 or a.shape[1] != src.ncols:
        raise ValueError(f"expected an (n, {src.ncols}) array for {src.text}, got shape {a.shape}")
    n = a.shape[0]
    k_out = dst.ncols
    if out is None or out.shape != (n, k_out) or out.dtype != ctx.dtype or not out.flags.c_contiguous:
        out = alloc_out(a, k_out, ctx.dtype)
    if status is None or status.shape != (n,):
        status = np.empty(n, dtype=np.uint8)
    if n == 0:
        return out, status
    if ref is not None:
        if src.kind != "quat" or src.layout != "wxyz":
            raise ValueError(f"a relative conversion takes quat:wxyz rows, not {src.text}")
        ref = np.ascontiguousarray(ref, dtype=ctx.dtype)
        if ref.shape != a.shape:
            raise ValueError(f"the reference has shape {ref.shape}, the rows {a.shape}")
        kern, vw, consts = _plan_relative(ctx, dst, positive)
    else:
        kern, vw, consts = _plan(ctx, src, dst, positive)
    fargs = frame.kernel_args(ctx.dtype) if frame is not None else _no_frame_args(ctx.dtype)
    row_bytes = (src.ncols + k_out) * ctx.dtype.itemsize + 1
    piece = max(1, min(n, ctx.max_alloc // (max(src.ncols, k_out) * ctx.dtype.itemsize)))
    if not ctx.unified:
        piece = min(piece, max(1, ctx.transfer_rows))  # double-buffered pieces (Pipeline)
    pipe = ctx.pipeline()
    start = 0
    try:
        while start < n:
            stop = min(n, start + piece)
            ai, oi, si = a[start:stop], out[start:stop], status[start:stop]
            m = stop - start
            try:
                q = pipe.next()
                bi, bo, bs = ctx.in_buffer(ai, q), ctx.out_buffer(oi), ctx.out_buffer(si)
                ins = (bi,) if ref is None else (bi, ctx.in_buffer(ref[start:stop], q))
                ctx.launch(kern, ctx.global_size(-(-m // vw)), *ins, bo, bs, np.int32(m), *consts,
                           np.int32(use_nontemporal(ctx, ai, oi)), *fargs, queue=q)
                ctx.read_back(bo, oi, (bs, si), queue=q, wait=pipe.wait)
            except cl.Error as exc:
                if _is_oom(exc) and piece > 1024:
                    pipe.drain()
                    piece //= 2
                    continue
                raise
            start = stop
        pipe.drain()
    except cl.Error as exc:
        raise RotcliError(
            f"OpenCL error on {ctx.choice.label} while converting {n} rows "
            f"({n * row_bytes / 1e6:.0f} MB): {exc}; try --device numpy or a smaller --chunk-rows"
        ) from None
    return out, status
