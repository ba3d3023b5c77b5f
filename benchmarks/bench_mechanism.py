"""Benchmark: designs classified per second, pivots-only and full truss (a benchmark, not a test).

Compares in the same run:

* batched: :func:`kiriskin.mechanism.batch.classify_arrays` (pivots-only, first-order
  test; and with the batched continuation check) and
  :func:`~kiriskin.mechanism.batch.full_truss_arrays` (full truss with the first-order
  prestress test);
* straightforward: per design, build the framework, fill a dense compatibility matrix
  bar by bar in Python, one ``numpy.linalg.svd`` (default BLAS threading), the forms
  and the same first-order test;
* the single-cell boundary: batched (``classify_arrays(..., boundary="single-cell")``,
  with the continuation check) against the per-design route it replaces in the maps
  (:func:`kiriskin.mechanism.classify.analyse` of each design's single-cell truss).

Designs: random asymmetric designs (w = 0, ℓ̄ in 0.1–0.4, λ in 0.1–π/4) where a
quarter have ℓ1 = ℓ3, ℓ2 = ℓ4 (so every branch of the classification is exercised).
Run: ``python benchmarks/bench_mechanism.py``.
"""

from __future__ import annotations

import time

import numpy as np

from kiriskin.design import Design
from kiriskin.mechanism.batch import classify_arrays, full_truss_arrays
from kiriskin.mechanism.kirigami import truss
from kiriskin.mechanism.stability import prestress_stability, stress_forms

RNG = np.random.default_rng(2025)


def designs(K: int):
    L = RNG.uniform(0.1, 0.4, (K, 4))
    L[: K // 4, 2:] = L[: K // 4, :2]
    lam = RNG.uniform(0.1, np.pi / 4, (K, 4))
    return L, lam


def naive_classify(l, lam, kind="pivots"):  # noqa: E741
    """Straightforward per-design dense implementation (the reference)."""
    from kiriskin.mechanism.assembly import dof_map, strain_vectors, trivial_motions
    from kiriskin.mechanism.linear import LinearAnalysis, Rank, remove_rigid

    fw = truss(Design("asymmetric", 0.0, 0.0, tuple(l), tuple(lam)), kind=kind)
    dofs = dof_map(fw)
    d = fw.dim
    r = fw.bar_vectors()
    V = strain_vectors(fw)
    Cf = np.zeros((fw.n_bars, dofs.n_full))
    for e, (i, j) in enumerate(fw.bars):
        n = r[e] / np.linalg.norm(r[e])
        for a in range(d):
            Cf[e, d * i + a] -= n[a]
            Cf[e, d * j + a] += n[a]
        for k in range(V.shape[1]):
            Cf[e, dofs.n_node_dofs + k] = n @ V[e, k]
    C = Cf[:, dofs.free]
    U, s, Vt = np.linalg.svd(C)
    rank = int(np.sum(s > 1e-9 * s[0]))
    R = trivial_motions(fw, dofs)
    D = remove_rigid(Vt[rank:].T, R)
    la = LinearAnalysis(fw, dofs, C, Rank(s, rank, 1e-9), U[:, rank:], D, R)
    if la.m == 0:
        return "none"
    G = stress_forms(la)
    return "infinitesimal" if prestress_stability(G, scale=1 / fw.length_scale).stable else "flex"


def rate(fn, K):
    t = time.perf_counter()
    fn()
    return K / (time.perf_counter() - t)


def main() -> None:
    K = 4000
    L, lam = designs(K)
    classify_arrays("asymmetric", 0.0, 0.0, L[:50], lam[:50])  # warm-up (imports, caches)
    r_first = rate(lambda: classify_arrays("asymmetric", 0.0, 0.0, L, lam, continuation=False,
                                           check_admissible=False), K)
    r_cont = rate(lambda: classify_arrays("asymmetric", 0.0, 0.0, L, lam, continuation=True,
                                          check_admissible=False), K)
    Kn = 300
    r_naive = rate(lambda: [naive_classify(L[k], lam[k]) for k in range(Kn)], Kn)
    print(f"pivots-only, batched, first-order test: {r_first:8.0f} designs/s (target >= 2000)")
    print(f"pivots-only, batched, + continuation  : {r_cont:8.0f} designs/s")
    print(f"pivots-only, per-design dense         : {r_naive:8.0f} designs/s   ratio {r_first / r_naive:.1f}x")
    from kiriskin.mechanism.classify import analyse

    r_one = rate(lambda: classify_arrays("asymmetric", 0.0, 0.0, L, lam, continuation=True, check_admissible=False,
                                         boundary="single-cell"), K)
    Ko = 200
    r_one_loop = rate(lambda: [analyse(truss(Design("asymmetric", 0.0, 0.0, tuple(L[k]), tuple(lam[k])),
                                             boundary="single-cell")) for k in range(Ko)], Ko)
    print(f"single cell, batched, + continuation  : {r_one:8.0f} designs/s")
    print(f"single cell, per-design analyse       : {r_one_loop:8.0f} designs/s   ratio {r_one / r_one_loop:.1f}x")
    Kf = 400
    full_truss_arrays("asymmetric", 0.0, 0.0, L[:10], lam[:10])
    r_full = rate(lambda: full_truss_arrays("asymmetric", 0.0, 0.0, L[:Kf], lam[:Kf]), Kf)
    Knf = 60
    r_full_naive = rate(lambda: [naive_classify(L[k], lam[k], kind="full") for k in range(Knf)], Knf)
    print(f"full truss, batched, first-order test : {r_full:8.0f} designs/s (target >= 100)")
    print(f"full truss, per-design dense          : {r_full_naive:8.0f} designs/s   ratio {r_full / r_full_naive:.1f}x")


if __name__ == "__main__":
    main()
