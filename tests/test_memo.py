"""workbench.memo: the bounded cache behind the module-level memories."""
import threading

import pytest

from workbench.memo import BoundedCache


def test_a_value_is_made_once_and_the_least_recently_used_goes_first():
    made = []
    c = BoundedCache(2)

    def make(k):
        return lambda: made.append(k) or k * 10

    assert c.get(1, make(1)) == 10 and c.get(2, make(2)) == 20 and c.get(1, make(1)) == 10
    assert made == [1, 2]
    c.get(3, make(3))                  # 2 was used least recently
    assert 1 in c and 3 in c and 2 not in c and len(c) == 2
    c.clear()
    assert len(c) == 0


def test_threads_missing_one_key_share_the_first_value_stored():
    c = BoundedCache(4)
    start = threading.Barrier(4)
    got = []

    def worker():
        start.wait()
        got.append(c.get("k", lambda: object()))

    threads = [threading.Thread(target=worker) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10)
    assert len(got) == 4 and len(c) == 1
    assert all(g is c.get("k", object) for g in got)          # one value, whoever made it first


@pytest.mark.parametrize("size", [0, -1, 1.5, True, "2"])
def test_a_bad_size_is_refused(size):
    with pytest.raises(ValueError, match="size"):
        BoundedCache(size)
