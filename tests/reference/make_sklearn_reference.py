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
from sklearn.tree import DecisionTreeRegressor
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
# Trees on a jittered training set: on a grid, equally good splits tie and scikit-learn's
# choice among them depends on its random feature order.
Kj = K + np.random.RandomState(1).uniform(-0.02, 0.02, size=K.shape)
Zj = np.column_stack([np.sin(2 * Kj[:, 0]) + Kj[:, 1], Kj[:, 0] * Kj[:, 1] ** 2, np.exp(-Kj[:, 0]) - Kj[:, 1]])
out["tree_K"] = Kj.tolist()
out["tree_Z"] = Zj.tolist()
out["tree"] = {}
for depth in (3, 4, 5, 6, 7, None):
    tree = DecisionTreeRegressor(max_depth=depth, min_samples_leaf=1, min_samples_split=2, random_state=0)
    tree.fit(Kj, Zj)
    out["tree"][str(depth or 0)] = {"predictions": tree.predict(Q).tolist(),
                                    "train_predictions": tree.predict(Kj).tolist(),
                                    "depth": int(tree.get_depth()), "leaves": int(tree.get_n_leaves())}
json.dump(out, sys.stdout, indent=1)
print()
