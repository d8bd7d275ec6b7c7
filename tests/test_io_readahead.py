"""rotcli.io.readahead: the reader thread one chunk ahead of the converter/writer."""

from __future__ import annotations

import threading
import time

import pytest

from rotcli.errors import RotcliError
from rotcli.io.readahead import read_ahead


def test_yields_everything_in_order():
    assert list(read_ahead(iter(range(1000)))) == list(range(1000))
    assert list(read_ahead(iter([]))) == []


def test_an_error_arrives_after_the_items_before_it():
    def items():
        yield 1
        yield 2
        raise RotcliError("in.csv: row 3: not a number")

    got = []
    with pytest.raises(RotcliError, match="row 3"):
        for x in read_ahead(items()):
            got.append(x)
    assert got == [1, 2]


def test_runs_at_most_depth_items_ahead():
    made = []

    def items():
        for i in range(100):
            made.append(i)
            yield i

    it = read_ahead(items(), depth=1)
    assert next(it) == 0
    time.sleep(0.3)
    # one handed over, one waiting in the queue, one made and waiting to be handed over
    assert len(made) <= 3
    it.close()


def test_stopping_early_ends_the_thread():
    def items():
        i = 0
        while True:
            yield i
            i += 1

    before = {t.ident for t in threading.enumerate()}
    it = read_ahead(items())
    assert next(it) == 0
    it.close()
    time.sleep(0.2)
    left = [t for t in threading.enumerate() if t.ident not in before and t.name == "rotcli-read-ahead"]
    assert left == []
