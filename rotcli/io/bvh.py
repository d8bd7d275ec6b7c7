"""BVH (Biovision Hierarchy) motion capture files read as a table, one row per frame.

Columns: ``time`` (frame index * Frame Time, float64: the double nearest to the exact decimal
product, so 3 * 0.033333 is written 0.099999), ``frame`` (int64, from 0), then one column per
channel named ``<joint>_<channel>`` in file order (``Hips_Xposition``, ``Hips_Zrotation``,
``mixamorig:Hips_Zrotation``).  Channel values stay the raw text of the file, so passthrough
is exact; rotation columns are parsed when asked for, as for CSV.  The MOTION section is read
in chunks of ``chunk_rows`` frames.  ``hierarchy_text`` keeps the HIERARCHY section as
written (line ends aside), for BVH output (rotcli.io.bvh_writer); with ``keep_text`` set, the
channels' text of the frames read is kept too (:meth:`BvhSource.channel_text`), so that BVH
output writes a value that did not change as the input wrote it (1.3570 stays 1.3570).

Rotation convention.  A joint's three rotation channels, in the order CHANNELS lists them,
compose as R = R_first * R_second * R_third (column vectors), each about the axis of the
already rotated frame: intrinsic Euler angles in channel order, in degrees.  So
'Zrotation Xrotation Yrotation' is rotcli's ``euler:ZXY:deg`` (scipy ``from_euler('ZXY',
a, degrees=True)``).  Sources:
- Blender's importer (io_anim_bvh/import_bvh.py) builds ``Euler(angles, rot_order_str[::-1])``:
  Blender's Euler order 'XYZ' applies X first (R = Rz Ry Rx), so the reversed channel order
  gives R = R_first R_second R_third;
- bvh-toolbox (OlafHaag/bvh-toolbox, bvh2csv.py) uses transforms3d axes ``'s' + order[::-1]``
  (static axes in reverse order), which is the same matrix;
- J. Thingvold's BVH notes (research.cs.wisc.edu/graphics/Courses/cs-838-1999/Jeff/BVH.html),
  as applied in a Maxon plugincafe thread ("BVH File to HPB and ZYX", 2014): row-vector
  matrices multiplied R = Y X Z for ZXY channels, i.e. Rz Rx Ry for column vectors.
Checked on the two files in tests/data (20tab/bvh-python): with this reading, forward
kinematics keeps the lowest end site within 1.6..2.7 cm of the floor over all 455 mocapbank
frames and the largest frame-to-frame joint rotation is 21 deg, while the extrinsic reading
sends the feet from -2.5 to 46.6 cm and jumps by 154 deg between frames.
"""

from __future__ import annotations

import re
import threading
from fractions import Fraction

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..timebase import SECONDS_MAX, SECONDS_MIN
from .arrays import numpy_to_arrow
from .reader import TableSource
from .streams import open_binary, read_raw, short
from .textscan import WHITESPACE, Header

CHANNELS = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")
_CANON = {c.lower(): c for c in CHANNELS}
_BLOCK = 1 << 20
_MAX_LINE = 1 << 20  # a hierarchy line longer than this is not BVH
_TO_SPACE = bytes.maketrans(b"\t\r\f\v", b"    ")


class BvhJoint:
    """A ROOT or JOINT of the hierarchy (End Sites carry no channels and are not kept)."""

    __slots__ = ("name", "parent", "channels", "line")

    def __init__(self, name: str, parent: "BvhJoint | None", line: int):
        self.name = name
        self.parent = parent
        self.channels: list[str] = []
        self.line = line

    @property
    def rotation_order(self) -> str | None:
        """'ZXY' for Zrotation Xrotation Yrotation; None unless all three rotations are there."""
        axes = "".join(c[0] for c in self.channels if c.endswith("rotation"))
        return axes if sorted(axes) == ["X", "Y", "Z"] else None


class BvhSource(TableSource):
    """An open BVH file; see the module docstring for its columns."""

    def __init__(self, path: str, opts):
        self.path = path
        self.name = "<stdin>" if path == "-" else path
        self.opts = opts
        self.format = "bvh"
        self.packed = []
        self._splitter = None
        self.notes: list[str] = []
        self.renamed: dict = {}
        self._closable = []
        self._started = False
        self.keep_text = False
        self._texts: list = []  # (first frame, rows, {channel: string array}) while keep_text
        self._text_lock = threading.Lock()
        if opts.chunk_rows is None or int(opts.chunk_rows) < 1:
            raise RotcliUsageError("--chunk-rows must be 1 or more", option="--chunk-rows")
        for option, value in (("--delimiter", opts.delimiter), ("--skip-rows", opts.skip_rows),
                              ("--comment", opts.comment), ("--no-header", opts.no_header)):
            if value:
                raise RotcliUsageError(f"{option} does not apply to BVH files ({self.name}); leave it out",
                                       option=option)
        raw, closable = open_binary(path)
        if closable:
            self._closable.append(raw)
        self._raw = raw
        self._line = 0
        self._keep = None  # the HIERARCHY lines as written, kept for BVH output
        try:
            self._read_hierarchy()
            self._read_motion_header()
        except BaseException:
            self.close()
            raise
        names = [f"{j.name}_{c}" for j in self.joints for c in j.channels]
        self.channel_columns = names
        self.columns = ["time", "frame"] + names
        self.nchannels = len(names)
        self.header = Header(names=list(self.columns), delimiter=WHITESPACE, data_offset=0,
                             data_line=self._line + 1)
        self.delimiter = WHITESPACE
        rot = sum(1 for j in self.joints if j.rotation_order)
        fps = 1.0 / float(self.frame_time) if self.frame_time else float("inf")
        self.notes.append(f"BVH: {_n(len(self.joints), 'joint')} ({rot} with 3 rotation channels), "
                          f"{_n(self.nchannels, 'channel')}, {_n(self.frames, 'frame')}, Frame Time "
                          f"{self.frame_time_text} s ({fps:.6g} fps)")

    # -- the text before the frames --------------------------------------------------------
    def _readline(self) -> str | None:
        """The next line as text (None at the end of the file); counts lines."""
        b = read_raw(self._raw.readline, _MAX_LINE, self.name)
        if not b:
            return None
        self._line += 1
        if self._line == 1 and b.startswith(b"\xef\xbb\xbf"):
            b = b[3:]
        if len(b) >= _MAX_LINE and not b.endswith(b"\n"):
            raise RotcliError(f"{self.name}: line {self._line}: a line of over {_MAX_LINE} bytes before MOTION; "
                              "this is not a BVH file")
        if b"\x00" in b:
            raise RotcliError(f"{self.name}: this is not a BVH file (binary data at line {self._line})")
        text = b.decode("utf-8", errors="replace")
        if self._keep is not None:
            self._keep.append(text.rstrip("\r\n"))
        return text.strip()

    def _fail(self, what: str) -> RotcliError:
        """The error naming this line: a value in the file, so a data error, exit 1, however
        absurd (issue 30: an out-of-range Frame Time was exit 2, as for an option)."""
        return RotcliError(f"{self.name}: line {self._line}: {what}")

    def _read_hierarchy(self) -> None:
        self._keep = []
        line = self._readline()
        while line == "":
            self._keep = []
            line = self._readline()
        if line is None or line.split()[0].upper() != "HIERARCHY":
            raise RotcliError(f"{self.name}: not a BVH file: it does not start with HIERARCHY "
                              f"(line {self._line}: {_clip(line or '')!r}); if it is a table, give "
                              "--input-format csv, tsv or txt")
        self.joints: list[BvhJoint] = []
        stack: list = []  # open blocks: BvhJoint or 'end' for End Site
        pending = None  # a ROOT/JOINT/End Site waiting for its '{'
        seen: dict = {}
        while True:
            line = self._readline()
            if line is None:
                raise self._fail("the file ends inside HIERARCHY, before MOTION")
            while line:
                word, rest = (re.split(r"\s+", line, maxsplit=1) + [""])[:2]
                key = word.upper()
                if word == "{" or word.startswith("{"):
                    if pending is None:
                        raise self._fail("'{' without a ROOT, JOINT or End Site before it")
                    stack.append(pending)
                    if isinstance(pending, BvhJoint):
                        self.joints.append(pending)
                    pending = None
                    line = line[1:].strip()
                    continue
                if word.startswith("}"):
                    if not stack:
                        raise self._fail("'}' closes nothing")
                    stack.pop()
                    line = line[1:].strip()
                    continue
                if pending is not None:
                    raise self._fail(f"expected '{{' after the {_what(pending)}, found {_clip(line)!r}")
                if key in ("ROOT", "JOINT"):
                    if (key == "ROOT") != (not any(isinstance(s, BvhJoint) for s in stack)):
                        raise self._fail(f"{word} {rest!r} is inside another joint" if key == "ROOT"
                                         else f"JOINT {rest!r} outside a ROOT")
                    if stack and stack[-1] == "end":
                        raise self._fail(f"{word} inside an End Site")
                    name = rest
                    if name.endswith("{"):
                        name = name[:-1].strip()
                        rest_of_line = "{"
                    else:
                        rest_of_line = ""
                    if not name:
                        raise self._fail(f"{word} without a name")
                    if name in seen:
                        seen[name] += 1
                        new = f"{name}.{seen[name]}"
                        self.notes.append(f"joint name {name!r} appears more than once; the one at line "
                                          f"{self._line} is called {new!r}")
                        name = new
                    else:
                        seen[name] = 0
                    parent = next((s for s in reversed(stack) if isinstance(s, BvhJoint)), None)
                    pending = BvhJoint(name, parent, self._line)
                    line = rest_of_line
                elif key == "END":
                    if not stack:
                        raise self._fail("End Site outside a joint")
                    pending = "end"
                    line = "{" if rest.endswith("{") else ""
                elif key == "OFFSET":
                    if not stack:
                        raise self._fail("OFFSET outside a joint")
                    line = ""
                elif key == "CHANNELS":
                    if not stack or stack[-1] == "end":
                        raise self._fail("CHANNELS outside a joint" if not stack else "CHANNELS in an End Site")
                    self._channels(stack[-1], rest)
                    line = ""
                elif key == "MOTION":
                    if stack:
                        raise self._fail(f"MOTION before the hierarchy is closed ({len(stack)} '}}' missing)")
                    if not self.joints:
                        raise self._fail("MOTION before any ROOT")
                    last = self._keep.pop().rstrip()
                    before = last[: len(last) - len(line)]
                    if before.strip():
                        self._keep.append(before.rstrip())
                    self.hierarchy_text = "\n".join(self._keep)
                    self._keep = None
                    return
                else:
                    raise self._fail(f"unexpected {_clip(line)!r} in HIERARCHY (expected ROOT, JOINT, End Site, "
                                     "OFFSET, CHANNELS, braces or MOTION)")

    def _channels(self, joint: BvhJoint, rest: str) -> None:
        parts = rest.split()
        if not parts or not parts[0].isdigit():
            raise self._fail(f"CHANNELS needs a count and channel names (got {_clip(rest)!r})")
        n, names = int(parts[0]), parts[1:]
        if len(names) != n:
            raise self._fail(f"CHANNELS says {n} but names {len(names)} channels")
        if joint.channels:
            raise self._fail(f"joint {joint.name!r} has a second CHANNELS line")
        out = []
        for c in names:
            canon = _CANON.get(c.lower())
            if canon is None:
                raise self._fail(f"unknown channel {c!r} (BVH channels are {', '.join(CHANNELS)})")
            if canon in out:
                raise self._fail(f"channel {canon} is listed twice for joint {joint.name!r}")
            out.append(canon)
        joint.channels = out

    def _read_motion_header(self) -> None:
        frames = None
        while frames is None:
            line = self._readline()
            if line is None:
                raise self._fail("the file ends after MOTION, before 'Frames:'")
            if not line:
                continue
            m = re.fullmatch(r"frames\s*:?\s*(\S+)", line, re.I)
            if not m or not m.group(1).isdigit():
                raise self._fail(f"expected 'Frames: N' after MOTION, found {_clip(line)!r}")
            frames = int(m.group(1))
        self.frames = frames
        self._frames_line = self._line
        while True:
            line = self._readline()
            if line is None:
                raise self._fail("the file ends before 'Frame Time:'")
            if line:
                break
        m = re.fullmatch(r"frame\s*time\s*:?\s*(\S+)", line, re.I)
        e = re.search(r"[eE]([+-]?\d+)$", m.group(1)) if m else None
        if e and abs(int(e.group(1))) > 1000:  # Fraction('1e999999999') would compute 10**(huge)
            raise self._fail(f"Frame Time {_clip(m.group(1))} s is out of range: give a number of seconds "
                             "between 1e-15 and 1e15 (0.0083333 for 120 fps)")
        try:
            ft = Fraction(m.group(1)) if m else None
        except (ValueError, ZeroDivisionError):
            ft = None
        if ft is None or ft <= 0:
            raise self._fail(f"expected 'Frame Time: SECONDS' (a positive number), found {_clip(line)!r}")
        if not SECONDS_MIN <= ft <= SECONDS_MAX:
            raise self._fail(f"Frame Time {_clip(m.group(1))} s is out of range: give a number of seconds "
                             "between 1e-15 and 1e15 (0.0083333 for 120 fps)")
        self.frame_time = ft
        self.frame_time_text = m.group(1)

    # -- frames ------------------------------------------------------------------------------
    def describe(self) -> str:
        return f"{self.name}: BVH, {len(self.joints)} joints, {self.nchannels} channels, {self.frames} frames"

    def empty_table(self, numeric=()):
        import pyarrow as pa

        numeric = set(numeric)
        arrays = [pa.array([], pa.float64()), pa.array([], pa.int64())]
        arrays += [pa.array([], pa.float64() if c in numeric else pa.string()) for c in self.channel_columns]
        return pa.table(arrays, names=self.columns)

    def _line_blocks(self):
        """Lists of physical lines (without b'\\n') of the MOTION section, as read."""
        carry = b""
        while True:
            block = read_raw(self._raw.read, _BLOCK, self.name)
            if not block:
                if carry:
                    yield [carry]
                return
            parts = (carry + block).split(b"\n")
            carry = parts.pop()
            if parts:
                yield parts

    def _raw_batches(self):
        n = max(1, int(self.opts.chunk_rows))
        buf: list = []
        at = 0
        first = self._line + 1  # physical line number of buf[at]
        done = 0
        for lines in self._line_blocks():
            if at:
                buf = buf[at:]
                at = 0
            buf.extend(lines)
            while len(buf) - at >= n:
                chunk = buf[at:at + n]
                at += n
                t = self._parse(chunk, first, done)
                first += len(chunk)
                if t is not None:
                    done += t.num_rows
                    yield t
        if len(buf) > at:
            chunk = buf[at:]
            t = self._parse(chunk, first, done)
            first += len(chunk)
            if t is not None:
                done += t.num_rows
                yield t
        if done < self.frames:
            raise RotcliError(
                f"{self.name}: the file ends after {done} of the {self.frames} frames that 'Frames:' "
                f"(line {self._frames_line}) announces (last line {first - 1}); the file is truncated"
            )

    def _parse(self, lines: list, first_line: int, done: int):
        """Physical lines starting at line ``first_line`` -> a record batch of their frames (None: none)."""
        import pyarrow as pa
        import pyarrow.csv as pcsv

        data = _single_spaced(b"\n".join(lines))
        names = self.channel_columns
        rows = None
        if data.strip():
            try:
                t = pcsv.read_csv(
                    pa.py_buffer(data + b"\n"),
                    read_options=pcsv.ReadOptions(column_names=names, use_threads=True, block_size=1 << 22),
                    parse_options=pcsv.ParseOptions(delimiter=" ", quote_char=False, ignore_empty_lines=True),
                    convert_options=pcsv.ConvertOptions(column_types={c: pa.string() for c in names},
                                                        strings_can_be_null=False, null_values=[]),
                )
            except (pa.ArrowInvalid, pa.ArrowNotImplementedError) as exc:
                raise self._bad_line(lines, first_line, exc) from None
            rows = t.num_rows
        else:
            rows = 0
        if done + rows > self.frames:
            k = self.frames - done  # frame lines of this chunk within the announced count
            for i, ln in enumerate(lines):
                if ln.strip():
                    if k == 0:
                        raise RotcliError(
                            f"{self.name}: line {first_line + i}: more frame lines than the {self.frames} "
                            f"that 'Frames:' (line {self._frames_line}) announces; fix the Frames: count"
                        )
                    k -= 1
        if rows == 0:
            return None
        frames = np.arange(done, done + rows, dtype=np.int64)  # through buffers: pa.array(ndarray) imports pandas
        columns = [self._times(done, rows), pa.Array.from_buffers(pa.int64(), rows, [None, pa.py_buffer(frames)])]
        columns += [c.combine_chunks() for c in t.columns]
        return pa.RecordBatch.from_arrays(columns, names=self.columns)

    def _numeric(self, table, numeric, row_offset):
        if self.keep_text and table.num_rows:
            texts = {c: table.column(c).combine_chunks() for c in self.channel_columns}
            with self._text_lock:
                self._texts.append((row_offset, table.num_rows, texts))
        return super()._numeric(table, numeric, row_offset)

    def channel_text(self, name: str, frames):
        """The input's text of channel ``name`` at the frame numbers ``frames`` (an int64 array);
        None where a frame was not read or is not kept."""
        import pyarrow as pa

        with self._text_lock:
            kept = list(self._texts)
        if not kept or frames.size == 0:
            return None
        lo, hi = int(frames.min()), int(frames.max())
        parts = [k for k in kept if k[0] <= hi and k[0] + k[1] > lo]
        if not parts or parts[0][0] > lo or parts[-1][0] + parts[-1][1] <= hi:
            return None
        first = parts[0][0]
        text = pa.concat_arrays([k[2][name] for k in parts])
        return text.take(pa.array(np.asarray(frames, dtype=np.int64) - first))

    def release_text(self, before: int) -> None:
        """Forget the kept text of frames before ``before`` (written already)."""
        with self._text_lock:
            self._texts = [k for k in self._texts if k[0] + k[1] > before]

    def _bad_line(self, lines, first_line, exc) -> RotcliError:
        n = self.nchannels
        for i, ln in enumerate(lines):
            vals = ln.split()
            if vals and len(vals) != n:
                why = "the line is truncated or damaged" if len(vals) < n else "check the CHANNELS lines"
                return RotcliError(
                    f"{self.name}: line {first_line + i}: {len(vals)} values, but the HIERARCHY declares "
                    f"{n} channels; {why}"
                )
            try:
                ln.decode("utf-8")
            except UnicodeDecodeError:
                return RotcliError(f"{self.name}: line {first_line + i}: not UTF-8 text")
        return RotcliError(f"{self.name}: cannot parse the MOTION section ({short(exc)})")

    def _times(self, start: int, rows: int):
        """k * Frame Time for k in [start, start+rows): the double nearest to each exact product."""
        import pyarrow as pa

        p, q = self.frame_time.numerator, self.frame_time.denominator
        last = start + rows - 1
        if last * p < 2 ** 53 and q < 2 ** 53:
            # both operands exact in float64, so IEEE division rounds the exact quotient k*p/q
            k = np.arange(start, start + rows, dtype=np.int64)
            return numpy_to_arrow((k * p).astype(np.float64) / float(q))
        return pa.array([float(k * self.frame_time) for k in range(start, start + rows)], pa.float64())


def _single_spaced(data: bytes) -> bytes:
    """Values separated by one space, none at line ends (CR, tabs and runs of blanks removed).

    bytes.replace, not re.sub: a regex substitution keeps one object per match until it joins
    them (3 GB and 6 s for a 75 MB file); these passes stay in C at about 2 copies of the data.
    """
    data = data.translate(_TO_SPACE)
    while b"  " in data:
        data = data.replace(b"  ", b" ")
    data = data.replace(b"\n ", b"\n").replace(b" \n", b"\n")
    return data.strip(b" ")


def _n(k: int, what: str) -> str:
    return f"{k} {what}{'' if k == 1 else 's'}"


def _what(pending) -> str:
    return "End Site" if pending == "end" else f"joint {pending.name!r}"


def _clip(s: str, n: int = 60) -> str:
    return s if len(s) <= n else s[: n - 3] + "..."
