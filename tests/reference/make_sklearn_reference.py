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
from sklearn.preprocessing import PolynomialFeatures, StandardScaler
from sklearn.linear_model import Ridge
from sklearn.svm import SVR, NuSVR
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, RBF, WhiteKernel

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

# Polynomial ridge: standardized inputs, PolynomialFeatures without bias, Ridge with an
# unpenalized intercept (solver "svd", the stable one).
out["poly"] = {}
for degree in range(1, 8):
    for alpha in (1e-6, 1e-2, 1.0):
        feats = PolynomialFeatures(degree, include_bias=False)
        phi = feats.fit_transform(scaler.transform(K))
        ridge = Ridge(alpha=alpha, solver="svd", fit_intercept=True).fit(phi, Z)
        out["poly"][f"{degree}/{alpha:g}"] = ridge.predict(feats.transform(scaler.transform(Q))).tolist()

# SVR: standardized inputs and standardized outputs, one model per output, explicit gamma.
yscaler = StandardScaler().fit(Z)
Zs = yscaler.transform(Z)
svr_cases = {
    "epssvr/rbf": lambda: SVR(kernel="rbf", C=10.0, epsilon=0.05, gamma=0.5, tol=1e-8),
    "epssvr/poly": lambda: SVR(kernel="poly", C=10.0, epsilon=0.05, gamma=0.5, degree=3, coef0=1.0, tol=1e-8),
    "nusvr/rbf": lambda: NuSVR(kernel="rbf", C=10.0, nu=0.473, gamma=0.5, tol=1e-8),
    "nusvr/poly": lambda: NuSVR(kernel="poly", C=0.1, nu=0.5, gamma=0.5, degree=3, coef0=1.0, tol=1e-8),
}
# The tolerance is tight (1e-8) because the two libsvm builds (Debian's 3.24 and the copy
# scikit-learn vendors) take slightly different paths and stop at points that differ by about
# tol; at 1e-8 both sit at the optimum. Where the dual is degenerate (nu-SVR, cubic kernel,
# the output k_s k_t^2 that lies in the kernel's feature space) the solver needs over 1e7
# iterations and the optimum is flat: those outputs are marked and not compared.
out["svr"] = {}
out["svr_iterations"] = {}
for name, make in svr_cases.items():
    models = [make().fit(scaler.transform(K), Zs[:, j]) for j in range(Z.shape[1])]
    pred = np.column_stack([m.predict(scaler.transform(Q)) for m in models])
    out["svr"][name] = yscaler.inverse_transform(pred).tolist()
    out["svr_iterations"][name] = [int(np.ravel(m.n_iter_)[0]) for m in models]


# GPR: scikit-learn's GaussianProcess (removed in 0.20) was universal kriging; modern kernels
# cannot express its L1 correlations or its GLS trend, so this is its algorithm, transcribed
# step by step from sklearn/gaussian_process/gaussian_process.py (0.19), with fixed theta.
def corr(name, theta, d):
    td = theta * np.abs(d)
    if name == "squared_exponential":
        return np.exp(-np.sum(theta * d ** 2, axis=1))
    if name == "absolute_exponential":
        return np.exp(-np.sum(td, axis=1))
    if name == "cubic":
        td = np.minimum(td, 1.0)
        return np.prod(1.0 - td ** 2 * (3.0 - 2.0 * td), axis=1)
    if name == "linear":
        return np.prod(np.maximum(0.0, 1.0 - td), axis=1)
    raise ValueError(name)


def kriging(name, theta, nugget, X, y, Xq):
    from scipy import linalg
    xm, xs = X.mean(0), X.std(0)
    ym, ys = y.mean(0), y.std(0)
    Xn, yn = (X - xm) / xs, (y - ym) / ys
    n = len(Xn)
    R = np.eye(n) * (1.0 + nugget)
    for i in range(n):
        for j in range(i + 1, n):
            R[i, j] = R[j, i] = corr(name, theta, (Xn[i] - Xn[j])[None, :])[0]
    C = linalg.cholesky(R, lower=True)
    F = np.ones((n, 1))
    Ft = linalg.solve_triangular(C, F, lower=True)
    Qm, G = linalg.qr(Ft, mode="economic")
    Yt = linalg.solve_triangular(C, yn, lower=True)
    beta = linalg.solve_triangular(G, Qm.T @ Yt)
    rho = Yt - Ft @ beta
    sigma2 = (rho ** 2).sum(axis=0) / n
    detR = (np.diag(C) ** (2.0 / n)).prod()
    likelihood = -sigma2.sum() * detR
    gamma = linalg.solve_triangular(C.T, rho)
    xq = (Xq - xm) / xs
    r = np.array([corr(name, theta, xq[i][None, :] - Xn) for i in range(len(xq))])
    mean = ym + ys * (np.ones((len(xq), 1)) @ beta + r @ gamma)
    rt = linalg.solve_triangular(C, r.T, lower=True)
    u = linalg.solve_triangular(G.T, Ft.T @ rt - np.ones((1, len(xq))))
    mse = np.outer(1.0 - (rt ** 2).sum(0) + (u ** 2).sum(0), sigma2 * ys ** 2)
    return mean, np.maximum(mse, 0.0), likelihood


out["gpr"] = {}
for name in ("squared_exponential", "absolute_exponential", "cubic", "linear"):
    theta = np.array([0.7, 1.3]) if name in ("squared_exponential", "absolute_exponential") else np.array([0.3, 0.4])
    mean, var, like = kriging(name, theta, 1e-2, K, Z, Q)
    out["gpr"][name] = {"theta": theta.tolist(), "nugget": 1e-2, "mean": mean.tolist(), "variance": var.tolist(),
                        "likelihood": float(like)}
# Cross-check of the transcription against scikit-learn's maintained GaussianProcessRegressor:
# with the squared exponential, an RBF kernel of length scale 1/sqrt(2 theta), a white-noise
# term of the nugget, and the GLS constant trend as the limit of a large constant kernel.
theta = np.array([0.7, 1.3])
xs_K = scaler.transform(K)
ys_Z = yscaler.transform(Z)
big = 1e6
kernel = ConstantKernel(1.0, "fixed") * RBF(1.0 / np.sqrt(2.0 * theta), "fixed") + \
    WhiteKernel(1e-2, "fixed") + ConstantKernel(big, "fixed")
gp = GaussianProcessRegressor(kernel, alpha=0.0, optimizer=None, normalize_y=False).fit(xs_K, ys_Z)
out["gpr_sklearn_squared_exponential"] = yscaler.inverse_transform(gp.predict(scaler.transform(Q))).tolist()

json.dump(out, sys.stdout, indent=1)
print()
