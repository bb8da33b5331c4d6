"""The executor seam: the same results on this process and on a pool."""

from __future__ import annotations

import math

from itcm.executor import execute


def test_a_pool_gives_what_one_process_gives():
    jobs = list(range(6))
    alone = dict(execute(math.factorial, jobs, 1))
    pooled = dict(execute(math.factorial, jobs, 2))
    assert alone == pooled == {k: math.factorial(k) for k in jobs}
