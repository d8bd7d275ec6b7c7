"""LineStream's line bookkeeping with NumPy (issue 29): the line count and the 'regular'
flag (every line one data row, so error messages may name the line) must be what the
bytes searches it replaced gave, block by block and through the reader."""

from __future__ import annotations

import io

import numpy as np

from rotcli.io.streams import LineStream


def _old_regular(blocks, last=b"\n"):
    """The oracle: the bytes.count / `in` version this replaced, applied block by block."""
    regular, lines = True, []
    for block in blocks:
        lines.append(block.count(b"\n"))
        if regular and (b'"' in block or b"\n\n" in block or b"\n\r\n" in block
                        or (last == b"\n" and block[:1] in b"\r\n")):
            regular = False
        last = block[-1:]
    return regular, lines


def test_check_regular_against_bytes_searches():
    """3,000 random blocks of rows with the odd CR, blank line, quote or leading line end,
    each checked on a fresh stream against the bytes searches.  Planted bug: leaving out
    the "\\n\\n" test (np.logical_and(nl[1:], nl[:-1])) fails this."""
    rng = np.random.default_rng(29)
    alphabet = np.frombuffer(b"0123456789.,-e", dtype=np.uint8)
    for i in range(3000):
        body = rng.choice(alphabet, rng.integers(1, 400)).tobytes()
        pos = np.sort(rng.choice(len(body), min(len(body), rng.integers(0, 12)), replace=False))
        parts, prev = [], 0
        for p in pos:
            parts.append(body[prev:p])
            prev = p
        parts.append(body[prev:])
        seps = [b"\n"] * 5 + [b"\r\n", b"\n\n", b"\n\r\n", b'"', b"\r"]
        block = b"".join(x + seps[rng.integers(len(seps))] for x in parts)
        if rng.random() < 0.1:
            block = rng.choice([b"\n", b"\r", b"\r\n"]) + block
        last = [b"\n", b"x", b"\r"][i % 3]
        s = LineStream(b"", io.BytesIO(b""))
        s._last = last
        s._check_regular(block)
        want_regular, want_lines = _old_regular([block], last)
        assert (s.regular, s._lines) == (want_regular, want_lines[0]), (block, last)


def test_stream_line_numbers_through_blocks(monkeypatch):
    """A 5,000-row text read in 1 KiB blocks: the same bytes out, the line count and the
    regular flag of the bytes searches; a blank line in the middle turns it off.
    Planted bug: _fill adding the count of the transformed block instead of raw_whole's
    (here: lines counted twice) fails this; so does dropping the "\\n\\n" test."""
    import rotcli.io.streams as streams

    monkeypatch.setattr(streams, "BLOCK", 1024)
    rows = b"".join(b"%d,0.%d,1e-%d\n" % (i, i * 7, i % 300) for i in range(5000))
    cut = rows.index(b"\n", 40000) + 1
    for data, regular in ((rows, True), (rows[:cut] + b"\n" + rows[cut:], False)):
        s = LineStream(data[:100], io.BytesIO(data[100:]), None, "x", first_line=2)
        out = s.read()
        assert out == data
        assert s.regular is regular
        assert s._line == 2 + data.count(b"\n")


def test_mmap_threshold_above_the_read_blocks():
    """steady_heap's glibc mmap threshold leaves the text reader's blocks (BLOCK bytes plus
    the carried part line, and their copies) on the heap, where their pages are reused: at
    1 MiB each one was mapped and faulted in afresh (220,000 page faults a 1e6-row CSV
    convert against 132,000).  Planted bug: MMAP_THRESHOLD = 1 << 20 fails this."""
    from rotcli.io import readahead, streams

    assert readahead.MMAP_THRESHOLD >= 2 * streams.BLOCK
    assert readahead.MMAP_THRESHOLD <= 4 << 20  # the peak RSS of a 5e6-row convert grew with it
