"""Benchmark: the explorer's friction and crawl endpoints after a slider move, cold and cached.

Times :func:`kiriskin.explore.motion.friction` (foam: the periodic strip; sand: the buried tube)
and :func:`kiriskin.explore.motion.crawl` (foam with the load basis; sand) for AP with λ2 nudged
each call (a new design: no cache can answer, "cold"), then the same queries again ("cached":
the LRU caches answer), then a crawl with a new stroke (on foam the friction table is cached, the
crawl alone; in sand the table reaches the stroke's opening, so a new stroke is a new table), an
ensemble of :data:`ENSEMBLE` samples, and HTTP round trips of the cold endpoints.
:func:`kiriskin.explore.api.state` of the same designs in the same run gives the ratio against the
page's main update. Median and 95th percentile of ``REPEAT`` calls; the issue's
budget is < 200 ms per update.
Run: ``.venv/bin/python benchmarks/bench_explore_friction.py``.
"""

from __future__ import annotations

import os
import platform
import urllib.request
from urllib.parse import urlencode


from bench_explore import timed  # noqa: E402 (this folder is on the path when the benchmark runs)

from kiriskin import catalogue
from kiriskin.explore import api, motion, server

REPEAT = 8
ENSEMBLE = 4
BUDGET_MS = 200.0




def moved(d, k, offset=0):
    """Queries of ``d`` with λ2 nudged (each call a new design)."""
    lam = list(d.lam)
    qs = []
    for i in range(k):
        lam[1] = d.lam[1] * (1 - 1e-4 * (i + 1 + offset))
        qs.append(api.design_query(d.with_(lam=tuple(lam), name="")))
    return qs


def main() -> None:
    print(f"# bench_explore_friction  python {platform.python_version()}  cpus {os.cpu_count()}  "
          f"load {os.getloadavg()[0]:.2f}  OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', '-')}")
    ap = catalogue.get("AP")
    api.state({"design": "SN"})  # imports
    motion.friction({"design": "SN"})
    motion.crawl({"design": "SN", "medium": "sand", "cycles": "1"})
    state_med, state_p95 = timed(api.state, moved(ap, REPEAT))
    print(f"state cell           AP  median {state_med:7.2f} ms   p95 {state_p95:7.2f} ms   (the reference)")
    cases = [("friction foam", motion.friction, {}), ("friction sand", motion.friction, {"medium": "sand"}),
             ("crawl foam load", motion.crawl, {}), ("crawl sand", motion.crawl, {"medium": "sand"})]
    worst = 0.0
    for k, (label, fn, extra) in enumerate(cases):
        qs = [dict(q, **extra) for q in moved(ap, REPEAT, offset=100 * (k + 1))]
        cold, cold95 = timed(fn, qs)
        hot, hot95 = timed(fn, qs)
        worst = max(worst, cold)
        print(f"{label:20s} AP  cold median {cold:7.2f} ms  p95 {cold95:7.2f} ms  ({cold / state_med:5.1f} x state)   "
              f"cached median {hot:6.3f} ms  p95 {hot95:6.3f} ms")
        if fn is motion.crawl:  # a new stroke: on foam the table is cached, the crawl alone; in sand the
            # table reaches the stroke's largest opening, so a new stroke is a new table
            new = [dict(q, stroke="12") for q in qs]
            med, p95 = timed(fn, new)
            how = "a new table: it reaches the stroke's opening" if extra.get("medium") == "sand" else "table cached"
            print(f"{label + ' new stroke':20s} AP  median {med:7.2f} ms  p95 {p95:7.2f} ms  ({how})")
    qs = [dict(q, ensemble=str(ENSEMBLE)) for q in moved(ap, 2, offset=900)]
    med, _ = timed(motion.friction, qs)
    print(f"friction foam, ensemble {ENSEMBLE}: median {med:7.1f} ms (a strip solve per sample, more for one that "
          "does not converge)")
    srv = server.start(port=0)
    try:
        # new designs next to the direct calls' (the strip's cost depends on the design: λ2 0.2 % off
        # AP's takes twice the time of λ2 0.01 % off)
        for k, path in enumerate(("friction", "crawl")):
            base = f"{srv.url}api/{path}?"
            med, p95 = timed(lambda q: urllib.request.urlopen(base + urlencode(q), timeout=60).read(),
                             moved(ap, REPEAT, offset=100 * (len(cases) + 1 + k)))
            print(f"HTTP /api/{path:8s} foam AP cold median {med:7.2f} ms   p95 {p95:7.2f} ms")
    finally:
        srv.shutdown()
        srv.server_close()
    print(f"worst cold median {worst:.1f} ms (budget {BUDGET_MS:.0f} ms): "
          + ("within" if worst < BUDGET_MS else "OVER — the page shows 'computing…' and the sliders do not wait"))
    print(f"# load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
