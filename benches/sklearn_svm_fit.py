#!/usr/bin/env python3
"""scikit-learn's NuSVC.fit on the pool `examples/svm_fit.rs export` writes, with the rows and parameters
`svm_fit fit` uses (docs/benchmarks.md, "Training"):

    python3 benches/sklearn_svm_fit.py target/bench/svm_pool.csv 10000

Rows: row `i * len // N` of the pool for i < N, the same indices as the Rust side. NuSVC(nu=0.2,
kernel="rbf", gamma=2/13, tol=1e-3, shrinking=True, cache_size=200), the features already standardised (no
scaler in the timing). Prints one JSON line like `svm_fit fit`: trainer, rows, seconds (fit only), support
vectors, accuracy on the training rows.
"""

import json
import sys
import time

try:
    import numpy as np
    from sklearn.svm import NuSVC
except ImportError as e:  # pragma: no cover - the message is the point
    sys.exit(
        f"sklearn_svm_fit.py needs NumPy and scikit-learn ({e}): python3 -m pip install numpy scikit-learn"
    )

NU = 0.2


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: sklearn_svm_fit.py POOL.csv N")
    pool, n = sys.argv[1], int(sys.argv[2])
    data = np.loadtxt(pool, delimiter=",", ndmin=2)
    k = data.shape[1] - 2  # label, group, then the shipped SVM's features
    y, x = data[:, 0] > 0.5, np.ascontiguousarray(data[:, 2:])
    if n > len(y):
        sys.exit(f"{n} rows asked, the pool has {len(y)}")
    idx = np.arange(n, dtype=np.int64) * len(y) // n
    xs, ys = x[idx], y[idx]
    gamma = 2.0 / k
    svc = NuSVC(nu=NU, kernel="rbf", gamma=gamma, tol=1e-3, shrinking=True, cache_size=200)
    t = time.perf_counter()
    svc.fit(xs, ys)
    secs = time.perf_counter() - t
    acc = float((svc.predict(xs) == ys).mean())
    print(
        json.dumps(
            {
                "library": "scikit-learn",
                "rows": int(len(ys)),
                "seconds": round(secs, 3),
                "n_sv": int(svc.support_vectors_.shape[0]),
                "train_accuracy": round(acc, 4),
                "nu": NU,
                "gamma": gamma,
                "sklearn": __import__("sklearn").__version__,
            }
        )
    )


if __name__ == "__main__":
    main()
