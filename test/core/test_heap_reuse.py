"""core.heap_reuse: after the policy, a freed block of an update's size is reused instead of
faulted in afresh (each fresh page costs a fault: 20-29 ms per 22 MB on the benchmark VM)."""

import subprocess
import sys

# 4 kB pages (numpy's huge-page advice off) so that the fault count measures the pages
_PROBE = """
import resource, sys
import numpy as np
import numpy._core.multiarray as ma
from touch_localizer.core.heap_reuse import keep_freed_memory
ma._set_madvise_hugepage(False)
if sys.argv[1] == "policy":
    assert keep_freed_memory()
n = 30 * 2**20 // 8  # 30 MB of float64: one block under the policy's mmap threshold
a = np.ones(n); del a
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
b = np.ones(n)
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def _faults_of_a_second_block(mode: str) -> int:
    out = subprocess.run(
        [sys.executable, "-c", _PROBE, mode], capture_output=True, text=True, check=True
    )
    return int(out.stdout.strip())


def test_a_freed_block_is_reused_under_the_policy():
    pages = 30 * 2**20 // 4096
    assert _faults_of_a_second_block("policy") < pages // 10
    # without it, glibc gives the block of that size fresh pages again
    assert _faults_of_a_second_block("default") > pages // 2


def test_the_policy_is_set_once_per_process():
    from touch_localizer.core.heap_reuse import keep_freed_memory

    assert keep_freed_memory() is keep_freed_memory()
