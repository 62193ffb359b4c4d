"""What the binding costs: the exact critical duration over 10,000 F/W values, called once
from Python on a numpy array, against the same loop in Rust (timed inside the extension, so
both run the same compiled code). Prints the times and their ratio; run from anywhere:

    python python/examples/bench_vectorised.py [N] [REPEATS]
"""

import sys
import time

import numpy as np

import entrain

n = int(sys.argv[1]) if len(sys.argv) > 1 else 10_000
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 5
pivot = entrain.Pivot.tetrahedral(0.008, 0.008)
f = np.geomspace(0.4, 25.0, n)

best_py, best_rust = float("inf"), float("inf")
for _ in range(repeats):  # alternate, keep the best of each: the machine's noise is one-sided
    t0 = time.perf_counter()
    py = pivot.critical_duration(f, 1.0)
    best_py = min(best_py, time.perf_counter() - t0)
    rust, rust_s = pivot._rust_loop_critical_duration(f.tolist(), 1.0)
    best_rust = min(best_rust, rust_s)
assert np.array_equal(py, np.asarray(rust)), "the two loops must give the same numbers"
print(f"{n} exact critical durations: Python call {best_py:.4f} s, Rust loop {best_rust:.4f} s, "
      f"ratio {best_py / best_rust:.3f} (best of {repeats})")
