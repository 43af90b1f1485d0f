#!/usr/bin/python3
"""Reference predictions from scikit-learn for the C++ learners' tests.

Run with Debian's own interpreter (it has python3-sklearn):
    /usr/bin/python3 tests/reference/make_sklearn_reference.py > tests/reference/sklearn_reference.json
The C++ tests compare against the committed JSON; scikit-learn is not needed to run them.
"""
import json
import sys

import numpy as np
import sklearn
from sklearn.neighbors import KNeighborsRegressor
from sklearn.preprocessing import StandardScaler

# A 6 x 5 grid over the paper's task range, three smooth targets.
ks, kt = np.meshgrid(np.linspace(0.0, 1.2, 6), np.linspace(0.5, 1.08, 5), indexing="ij")
K = np.column_stack([ks.ravel(), kt.ravel()])
Z = np.column_stack([np.sin(2 * K[:, 0]) + K[:, 1], K[:, 0] * K[:, 1] ** 2, np.exp(-K[:, 0]) - K[:, 1]])

# Queries off the grid (jittered, so that neighbour distances do not tie) and exact hits.
rng = np.random.RandomState(0)
jittered = K[rng.choice(len(K), 12, replace=False)] + rng.uniform(-0.05, 0.05, size=(12, 2))
hits = K[[0, 7, 29]]
Q = np.vstack([jittered, hits])

scaler = StandardScaler().fit(K)
out = {"sklearn_version": sklearn.__version__, "K": K.tolist(), "Z": Z.tolist(), "queries": Q.tolist(),
       "knn": {}}
for weights in ("uniform", "distance"):
    out["knn"][weights] = {}
    for n in range(1, 8):
        model = KNeighborsRegressor(n_neighbors=n, weights=weights, algorithm="brute")
        model.fit(scaler.transform(K), Z)
        out["knn"][weights][str(n)] = model.predict(scaler.transform(Q)).tolist()
json.dump(out, sys.stdout, indent=1)
print()
