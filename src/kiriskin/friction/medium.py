"""The medium a skin is dragged through, picked by name: ``"foam"`` or ``"sand"``.

``foam`` is the paper's drag test on PE foam (:class:`~kiriskin.friction.params.DragSetup`, the
tube and strip predictors); ``sand`` a bed of dry grains (:class:`~kiriskin.friction.sand.Sand`,
granular resistive force theory). The friction CLI and a crawl model pick one by name:

>>> medium_from_name("sand", depth_mm=80).depth_mm
80
>>> medium_from_name("foam", mu=0.3).mu
0.3
>>> medium_name(medium_from_name("sand"))
'sand'
"""

from __future__ import annotations

from kiriskin.errors import bad_value
from kiriskin.friction.params import DragSetup
from kiriskin.friction.sand import Sand

#: The media by name.
MEDIA: dict[str, type] = {"foam": DragSetup, "sand": Sand}


def medium_from_name(name: str, **params):
    """The medium ``name`` (:data:`MEDIA`) with ``params`` (its dataclass fields; unknown ones are refused)."""
    if name not in MEDIA:
        raise bad_value("medium", " or ".join(repr(k) for k in MEDIA), name)
    cls = MEDIA[name]
    fields = set(cls.__dataclass_fields__)
    unknown = sorted(set(params) - fields)
    if unknown:
        raise bad_value(f"{name} parameters", "among " + ", ".join(sorted(fields)), ", ".join(unknown))
    return cls(**params)


def medium_name(medium) -> str:
    """The name of a medium object (inverse of :func:`medium_from_name`)."""
    for name, cls in MEDIA.items():
        if isinstance(medium, cls):
            return name
    raise bad_value("medium", "a DragSetup (foam) or a Sand", type(medium).__name__)
