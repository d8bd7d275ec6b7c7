"""``rotcli devices``: list OpenCL platforms and devices."""

from __future__ import annotations

import json
import time

import click

from ..errors import RotcliError
from .options import CONTEXT_SETTINGS, debug_option, engine_options, note


def _mem(n: int) -> str:
    for unit, size in (("GiB", 1 << 30), ("MiB", 1 << 20)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{n} B"


@click.command("devices", context_settings=CONTEXT_SETTINGS)
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
@click.option("--build", is_flag=True,
              help="Build every OpenCL program of the device (--device, default the default one) "
              "now, so no later job waits for a kernel build.")
@engine_options
@debug_option
def devices(as_json, build, device, precision):
    """List every OpenCL platform and device, and which one rotcli uses by default.

    \b
    Example:
      rotcli devices
      rotcli devices --json | jq '.devices[] | select(.fp64)'
      rotcli devices --build                       (after installing: build all kernels)
      rotcli devices --build --device 0:0 --precision single
    The index P:D is what --device (or ROTCLI_DEVICE) takes.
    """
    if build:
        _build(device, precision)
        return
    from ..engine.device import list_devices

    infos = list_devices()
    default = next((d.index for d in infos if d.default), "numpy")
    if as_json:
        payload = {
            "devices": [d.as_dict() for d in infos],
            "default": default,
            "fallback": "numpy",
        }
        click.echo(json.dumps(payload, indent=2))
        return
    if not infos:
        click.echo(
            "No OpenCL platform found on this machine. rotcli will use the NumPy reference path "
            "(--device numpy); for the CPU OpenCL device install it with: pip install 'pyopencl[pocl]'"
        )
        return
    headers = ("P:D", "platform", "device", "type", "CUs", "global mem", "max WG", "fp64", "OpenCL C", "")
    rows = [
        (
            d.index,
            d.platform,
            d.name,
            d.type + (" simulator" if d.simulator else ""),
            str(d.compute_units),
            _mem(d.global_mem_bytes),
            str(d.max_work_group_size),
            "yes" if d.fp64 else "no",
            d.opencl_c_version.replace("OpenCL C ", ""),
            "default" if d.default else "",
        )
        for d in infos
    ]
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(headers)]
    for r in [headers, *rows]:
        click.echo("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    click.echo("Also available: numpy (the NumPy reference path, --device numpy).")


def _report_points(total: int) -> set:
    """The counts after which a build off a terminal prints a line: every tenth of the
    programs (at least every program of a short list) and the last."""
    step = max(1, -(-total // 10))
    return set(range(step, total, step)) | {total}


def _build(device, precision):
    """Build (or load from the caches) every program of one device and precision."""
    from ..conversion.arrays import Converter
    from ..engine.prebuild import build_all, programs, uncached

    conv = Converter(device, precision)
    for line in conv.notes:
        note(line)
    if conv._ctx is None:
        raise RotcliError("no OpenCL device to build for: the NumPy reference path needs no kernels")
    label = f"{conv.device_label} ({conv.precision})"
    is_tty = click.get_text_stream("stderr").isatty()
    todo = len(uncached(conv._ctx))
    t0 = time.perf_counter()

    def progress(done, total):
        text = f"building OpenCL programs for {label}: {done}/{total} ({time.perf_counter() - t0:.0f} s)"
        if is_tty:
            click.echo("\r" + text, err=True, nl=done == total)
        elif done in _report_points(total):
            click.echo(text, err=True)  # a log or a pipe: a line every tenth (issue 33)

    if todo:
        note(f"note: {todo} of {len(programs(conv._ctx))} programs are not cached yet; each takes "
             "seconds to build, once")
    count, seconds = build_all(conv._ctx, progress)
    click.echo(f"built {count} OpenCL programs for {label} in {seconds:.1f} s; they are cached for later runs")
