"""The shell model handed to CalculiX and its Abaqus-style ``.inp`` text.

:class:`ShellModel` is plain arrays: nodes, elements of one type (``S6`` quadratic
triangles for kirigami; ``S8``/``S4``/``S4R``/``S3`` for validation), a section index per
element, named node sets and linear constraints (``*EQUATION`` rows of up to four terms).
The writers below turn it into the deck cards; numbers are written with at most 19
characters, since ccx reads a field of 20 characters and silently truncates the rest
(a 21-character ``4.583333333333334e-05`` becomes ``4.583333333333334e-0``).

Node and element ids in the deck are the 0-based indices plus one.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from kiriskin.errors import bad_value

#: Nodes per element of the supported shell types.
NODES_PER_ELEMENT = {"S3": 3, "S6": 6, "S4": 4, "S4R": 4, "S8": 8, "S8R": 8}


@dataclass(frozen=True)
class Section:
    """A shell section: ``thickness`` (mm) of a material with ``E`` (MPa), ``nu``, ``density`` (t/mm³)."""

    name: str
    thickness: float
    E: float
    nu: float
    density: float = 1.27e-9  # PETG, 1270 kg/m³

    def __post_init__(self) -> None:
        if not self.thickness > 0:
            raise bad_value(f"section {self.name}: thickness", "thickness > 0 (mm)", self.thickness)
        if not self.E > 0:
            raise bad_value(f"section {self.name}: E", "E > 0 (MPa)", self.E)


@dataclass(frozen=True)
class Equations:
    """Linear constraints ``Σ c_i u(node_i, dof_i) = 0`` (k rows, up to 4 terms; node −1 pads).

    The first term of a row is its dependent degree of freedom (coefficient 1), which must
    not be constrained anywhere else.
    """

    nodes: np.ndarray  # (k, 4) int
    dofs: np.ndarray  # (k, 4) int, 1..3
    coef: np.ndarray  # (k, 4) float

    @staticmethod
    def empty() -> "Equations":
        return Equations(np.zeros((0, 4), np.int64), np.zeros((0, 4), np.int64), np.zeros((0, 4)))

    def __len__(self) -> int:
        return len(self.nodes)

    def __add__(self, other: "Equations") -> "Equations":
        return Equations(np.concatenate([self.nodes, other.nodes]), np.concatenate([self.dofs, other.dofs]),
                         np.concatenate([self.coef, other.coef]))


def ties(slaves, masters, shifts=None, dummies=None) -> Equations:
    """Translation ties ``u_s = u_m + Σ_j shift_j u_Dj`` for every pair and each of the 3 dofs.

    ``shifts`` (k, 2) lattice shifts of the slave from the master and ``dummies`` (2,) the
    macro-strain dummy nodes (their displacements are ``(F − I) a_j``); without them a
    plain tie ``u_s = u_m``.
    """
    s = np.asarray(slaves, np.int64)
    m = np.asarray(masters, np.int64)
    k = len(s)
    nodes = np.full((k, 3, 4), -1, np.int64)
    coef = np.zeros((k, 3, 4))
    dofs = np.zeros((k, 3, 4), np.int64)
    d = np.arange(1, 4)
    nodes[:, :, 0], nodes[:, :, 1] = s[:, None], m[:, None]
    coef[:, :, 0], coef[:, :, 1] = 1.0, -1.0
    dofs[:, :, 0] = dofs[:, :, 1] = d
    if shifts is not None:
        sh = np.asarray(shifts, float).reshape(k, 2)
        for j in range(2):
            nodes[:, :, 2 + j] = np.where(sh[:, j, None] != 0, dummies[j], -1)
            coef[:, :, 2 + j] = -sh[:, j, None]
            dofs[:, :, 2 + j] = d
    return Equations(nodes.reshape(-1, 4), dofs.reshape(-1, 4), coef.reshape(-1, 4))


@dataclass(frozen=True)
class ShellModel:
    """Nodes (N, 3), elements (E, k) of type ``etype``, ``section`` (E,) into ``sections``,
    named node sets (0-based index arrays), equations, and ``extra_nodes`` (dummy or reference
    nodes that belong to no element)."""

    nodes: np.ndarray
    elements: np.ndarray
    etype: str
    section: np.ndarray
    sections: tuple[Section, ...]
    node_sets: dict = field(default_factory=dict)
    equations: Equations = field(default_factory=Equations.empty)

    def __post_init__(self) -> None:
        if self.etype not in NODES_PER_ELEMENT:
            raise bad_value("etype", f"one of {sorted(NODES_PER_ELEMENT)}", self.etype)
        if self.elements.ndim != 2 or self.elements.shape[1] != NODES_PER_ELEMENT[self.etype]:
            raise bad_value("elements", f"an (E, {NODES_PER_ELEMENT[self.etype]}) array for {self.etype}",
                            self.elements.shape)

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    def with_(self, **kw) -> "ShellModel":
        return replace(self, **kw)

    def mass_scaled(self, factor: float) -> "ShellModel":
        """The model with every section's density times ``factor`` (the quasi-static use of
        ``*DYNAMIC``: periods brought up to a fraction of the step); ``factor == 1`` returns it unchanged."""
        if factor == 1.0:
            return self
        return self.with_(sections=tuple(replace(sec, density=sec.density * factor) for sec in self.sections))


def num(x: float) -> str:
    """A number in at most 19 characters (ccx reads 20).

    >>> num(4.583333333333334e-05), num(2200.0), num(-1.0 / 3.0)
    ('4.58333333333e-05', '2200', '-0.333333333333')
    """
    s = f"{float(x):.12g}"
    if len(s) > 19:  # pragma: no cover - .12g is at most 18 characters
        s = f"{float(x):.10e}"
    return s


def _rows(ids: np.ndarray, per_line: int = 8) -> list[str]:
    ids = np.asarray(ids, np.int64).ravel() + 1
    return [", ".join(map(str, ids[i:i + per_line])) for i in range(0, len(ids), per_line)]


def model_cards(model: ShellModel) -> list[str]:
    """Model data: nodes, elements, sets, materials, sections and equations."""
    out = ["*HEADING", "kiriskin.fe shell model (mm, N, MPa)", "*NODE"]
    X = model.nodes
    out += [f"{i + 1}, {num(x)}, {num(y)}, {num(z)}" for i, (x, y, z) in enumerate(X)]
    for si, sec in enumerate(model.sections):
        sel = np.flatnonzero(model.section == si)
        if len(sel) == 0:
            continue
        out.append(f"*ELEMENT, TYPE={model.etype}, ELSET=E_{sec.name}")
        out += [f"{e + 1}, " + ", ".join(str(v + 1) for v in model.elements[e]) for e in sel]
    used = [sec for si, sec in enumerate(model.sections) if np.any(model.section == si)]
    out.append("*ELSET, ELSET=EALL")
    out += [f"E_{sec.name}" for sec in used]
    out.append("*NSET, NSET=NALL")
    out += _rows(np.arange(model.n_nodes))
    for name, ids in model.node_sets.items():
        if len(ids):
            out.append(f"*NSET, NSET={name}")
            out += _rows(ids)
    for sec in used:
        out += [f"*MATERIAL, NAME=M_{sec.name}", "*ELASTIC", f"{num(sec.E)}, {num(sec.nu)}",
                "*DENSITY", num(sec.density),
                f"*SHELL SECTION, ELSET=E_{sec.name}, MATERIAL=M_{sec.name}", num(sec.thickness)]
    out += equation_cards(model.equations)
    return out


def equation_cards(eq: Equations) -> list[str]:
    """``*EQUATION`` cards (one row of up to four terms per equation)."""
    if len(eq) == 0:
        return []
    out = ["*EQUATION"]
    for n, d, c in zip(eq.nodes, eq.dofs, eq.coef):
        keep = n >= 0
        out.append(str(int(keep.sum())))
        out.append(", ".join(f"{int(a) + 1}, {int(b)}, {num(v)}" for a, b, v in zip(n[keep], d[keep], c[keep])))
    return out


def boundary(nodes, first: int, last: int | None = None, value: float | None = None) -> list[str]:
    """``*BOUNDARY`` rows fixing (or prescribing ``value`` to) dofs ``first..last`` of nodes."""
    last = first if last is None else last
    tail = "" if value is None else f", {num(value)}"
    return [f"{int(n) + 1}, {first}, {last}{tail}" for n in np.asarray(nodes, np.int64).ravel()]
