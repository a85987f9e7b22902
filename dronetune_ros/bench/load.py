"""Other work on the machine, for benchmarks that measure under it: processes that keep CPUs busy."""
from __future__ import annotations

import subprocess
import sys
from contextlib import contextmanager


@contextmanager
def busy_cpus(n: int):
    """``n`` processes spinning in a Python loop while the block runs (0: none), ended on exit."""
    burners = [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(n)]
    try:
        yield
    finally:
        for proc in burners:
            proc.terminate()
        for proc in burners:
            proc.wait(10)
