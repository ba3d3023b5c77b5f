"""kiriskin.locomotion: from a skin's friction to the motion of a crawling robot.

::

    table   friction tables: friction per mm of skin, forward and backward, against the opening
            (constant, any function sampled once, the periodic strip on the foam)
    crawl   the reduced crawl: a 1D body stretched and released by an actuator inside it, the anchor
            and every section's displacement by quasi-static force balance

A design's crawl is :func:`kiriskin.locomotion.crawl.crawl` (the package's ``crawl`` is that module).
Above the friction predictors (:mod:`kiriskin.friction`), which do not import it.
"""

from kiriskin.locomotion.crawl import CrawlResult, closed_form, crawl_body
from kiriskin.locomotion.table import (ConstantFriction, FrictionTable, TabulatedFriction, strip_table,
                                       tabulate)

__all__ = ["ConstantFriction", "CrawlResult", "FrictionTable", "TabulatedFriction", "closed_form", "crawl_body",
           "strip_table", "tabulate"]
