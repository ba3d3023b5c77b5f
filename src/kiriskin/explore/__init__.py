"""The design explorer: a JSON API over the library and a local web app (``kiriskin explore``).

Layers (imports point one way, toward the core):

* :mod:`kiriskin.explore.api` — plain functions ``query -> dict`` (or bytes for
  downloads). Every number the page shows comes from here, computed by the same
  library functions as the CLI (``api.show`` *is* :func:`kiriskin.report.design_record`).
* :mod:`kiriskin.explore.motion` — ``/api/friction`` and ``/api/crawl``: the strip's or the
  sand's drag and the reduced crawl of :mod:`kiriskin.friction` and :mod:`kiriskin.locomotion`
  (on foam the crawl *is* ``kiriskin crawl --json``'s record), cached per design and arguments.
* :mod:`kiriskin.explore.server` — a ``ThreadingHTTPServer`` of the standard library
  that routes ``/api/*`` to :mod:`~kiriskin.explore.api` and serves the single page and
  its vendored three.js from the package data (``static/``). No network at run time.

See ``docs/explore.md`` for the endpoints and a worked example.
"""
