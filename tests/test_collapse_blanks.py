"""Whitespace-separated text (TUM, KITTI, .txt) without a regex substitution per blank.

`collapse_blanks` ran `re.sub` over every block: 10 s of a 160 MB TUM file (1e6 poses),
four times the CSV of the same numbers, and most of `rotcli compare`'s time.  The plain
path now uses bytes.replace; its oracle is the regex it replaced, on random blocks of blanks,
tabs, CR, LF and text.  Planted bug: stripping " \\n" before " \\r\\n" fails on b"1 \\r\\t\\n\\r".
"""

from __future__ import annotations

import random

from rotcli.io.quoting import _EDGES, _RUNS, collapse_blanks


def _regex(block: bytes) -> bytes:
    return _EDGES.sub(b"", _RUNS.sub(b" ", block))


def test_plain_blocks_collapse_as_the_regex_did():
    rng = random.Random(34)
    alphabet = [b" ", b"\t", b"\n", b"\r", b"a", b"1", b".", b"\r\n", b"  ", b"\t\t "]
    for _ in range(60000):
        block = b"".join(rng.choice(alphabet) for _ in range(rng.randint(0, 16)))
        assert collapse_blanks(block) == _regex(block), block
    assert collapse_blanks(b"1 \r\t\n\r") == b"1 \r\n\r"


def test_a_tum_block_is_returned_as_it_is():
    block = b"".join(b"1403715524.%09d 0.1 -2.5 3e-05 0 0 0 1\n" % k for k in range(1000))
    assert collapse_blanks(block) is block  # nothing to change: no copy
