"""The opt-in mark of the suite's longest repetitions.

``long_test`` skips a test (or one parameter of it) unless ``RIP_OPT_LONG_TESTS=1`` is set: the
whole suite stays within its ten minutes on two cores while the extra seeds of the minute-long
missions (the first seed of each always runs) stay one environment variable away (README, Tests).
"""

from __future__ import annotations

import os

import pytest

long_test = pytest.mark.skipif(not os.environ.get("RIP_OPT_LONG_TESTS"),
                               reason="a repetition of a long mission: set RIP_OPT_LONG_TESTS=1")


def first_seed_always(seeds: tuple[int, ...], always: int = 1) -> list[object]:
    """``seeds`` as pytest parameters: the first ``always`` always, the others marked :data:`long_test`."""
    return [seed if k < always else pytest.param(seed, marks=long_test) for k, seed in enumerate(seeds)]
