"""The design parameters of one LSM, in SI."""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from typing import Any

import casadi as ca

_DEG = 180 / math.pi
#: How :class:`Design` shows its fields: display unit and factor from SI.
_DISPLAY = {
    "T_prime": ("N*m/deg", 1 / _DEG),
    "q_st": ("deg", _DEG),
    "k": ("N/mm", 1e-3),
    "l0": ("mm", 1e3),
    "l_st": ("mm", 1e3),
    "e": ("mm", 1e3),
    "r": ("mm", 1e3),
    "d": ("mm", 1e3),
    "L_tor": ("mm", 1e3),
    "phi": ("deg", _DEG),
    "R": ("mm", 1e3),
}


#: The parameters each spring group has of its own (the rest are the mechanism's: the torsion bar, R).
GROUP_PARAMETERS = ("k", "l0", "l_st", "e", "r", "phi")
#: The fields of a :class:`SpringGroup`, in the order of the design vector.
GROUP_FIELDS = ("count",) + GROUP_PARAMETERS


@dataclass(frozen=True)
class SpringGroup:
    """One group of springs with its own geometry (issue 21; model.md section 1b).

    Half the group's springs have their inner hinge at +phi, half at -phi; fields may be floats or
    CasADi symbols.

    Attributes
    ----------
    count : number of springs of the group
    k : rate of one spring, N/m
    l0 : free length, m
    l_st : installed length at q = 0, m
    e : outer hinge to LSM axis, m
    r : inner hinge to LSM axis, m
    phi : angular offset of the inner hinges, rad
    """

    count: Any
    k: Any
    l0: Any
    l_st: Any
    e: Any
    r: Any
    phi: Any = 0.0

    def to_dict(self) -> dict:
        """The fields as floats (count as int), SI."""
        out = {f: float(getattr(self, f)) for f in GROUP_FIELDS}
        out["count"] = int(round(out["count"]))
        return out


def _shown(name: str, value) -> str:
    """``name=value`` in its display unit; a symbolic value (of the NLP) as CasADi prints it."""
    if isinstance(value, (ca.SX, ca.MX)):
        return f"{name}={value}"
    unit, factor = _DISPLAY.get(name, ("", 1.0))
    return f"{name}={float(value) * factor:.6g}" + (f" {unit}" if unit else "")


@dataclass(frozen=True)
class Design:
    """One low-stiffness mechanism (paper section 2.2; model.md sections 1-1b).

    Fields may be floats or CasADi symbols (the NLP builds a symbolic Design); the problem
    loader validates numeric designs.

    Attributes
    ----------
    T_prime : torsional stiffness of the torsion bar, N*m/rad
    q_st : pre-twist of the torsion bar at the working point, rad
    k : rate of one compression spring, N/m
    l0 : free length of one spring, m
    l_st : installed spring length at q = 0, m
    e : outer hinge to LSM axis, m
    r : inner hinge to LSM axis, m
    d : torsion bar diameter, m
    L_tor : torsion bar active length, m
    phi : angular offset of the inner hinges (half the springs +phi, half -phi), rad
    n_springs : number of springs (of the first group when there are more)
    R : reel radius, m
    more_groups : the spring groups after the first (:class:`SpringGroup`), each with its own rate, lengths,
        hinge radii and offset; empty for the paper's one group. The flat spring fields (k .. phi,
        n_springs) are the first group's; :attr:`groups` lists them all.

    Examples
    --------
    >>> import math
    >>> Design(T_prime=2.52 / (math.pi / 180), q_st=0.35, k=18e3, l0=0.1, l_st=0.077, e=0.1, r=0.03,
    ...        d=9.4e-3, L_tor=0.4).k
    18000.0
    """

    T_prime: Any
    q_st: Any
    k: Any
    l0: Any
    l_st: Any
    e: Any
    r: Any
    d: Any
    L_tor: Any
    phi: Any = 0.0
    n_springs: Any = 8
    R: Any = 0.1
    more_groups: tuple = ()

    @property
    def groups(self) -> tuple:
        """Every spring group, the first made of the flat fields: tuple of :class:`SpringGroup`."""
        first = SpringGroup(self.n_springs, self.k, self.l0, self.l_st, self.e, self.r, self.phi)
        return (first,) + tuple(self.more_groups)

    @property
    def n_groups(self) -> int:
        return 1 + len(self.more_groups)

    @property
    def spring_count(self):
        """The number of springs of every group together."""
        return sum((g.count for g in self.groups[1:]), self.n_springs)

    def group(self, i: int) -> Design:
        """The one-group design of group ``i`` (0-based): the torsion bar and R shared, the springs of group i
        only. The model sums the springs' terms over these."""
        if i == 0 and not self.more_groups:
            return self
        g = self.groups[i]
        return dataclasses.replace(
            self, k=g.k, l0=g.l0, l_st=g.l_st, e=g.e, r=g.r, phi=g.phi, n_springs=g.count, more_groups=()
        )

    def with_counts(self, counts) -> Design:
        """A copy with the springs of each group set (as many counts as groups)."""
        counts = tuple(counts)
        if len(counts) != self.n_groups:
            raise ValueError(f"{len(counts)} spring counts for a design of {self.n_groups} groups")
        if not self.more_groups:
            return dataclasses.replace(self, n_springs=counts[0])
        return self.with_groups(dataclasses.replace(g, count=n) for g, n in zip(self.groups, counts))

    def with_groups(self, groups) -> Design:
        """A copy whose spring groups are ``groups`` (SpringGroup or dicts of its fields, the first into the
        flat fields)."""
        gs = tuple(g if isinstance(g, SpringGroup) else SpringGroup(**g) for g in groups)
        if not gs:
            raise ValueError("a design needs at least one spring group")
        first = gs[0]
        return dataclasses.replace(
            self,
            k=first.k,
            l0=first.l0,
            l_st=first.l_st,
            e=first.e,
            r=first.r,
            phi=first.phi,
            n_springs=first.count,
            more_groups=gs[1:],
        )

    def __repr__(self) -> str:
        """The design in engineering units (N*m/deg, deg, N/mm, mm), e.g. ``Design(T_prime=2.52 N*m/deg, ...)``;
        a symbolic field (of the NLP) shows as CasADi prints it."""
        parts = []
        for f in dataclasses.fields(self):
            if f.name == "more_groups":
                continue
            value = getattr(self, f.name)
            parts.append(_shown(f.name, value))
        for i, g in enumerate(self.more_groups, start=2):
            parts.append(f"group_{i}=({' '.join(_shown(name, getattr(g, name)) for name in GROUP_FIELDS)})")
        return f"Design({', '.join(parts)})"

    @classmethod
    def from_dict(cls, data: dict) -> Design:
        """The design of a :meth:`to_dict` (its ``"groups"``, when there, give the spring groups)."""
        flat = {k: v for k, v in data.items() if k != "groups"}
        design = cls(**flat)
        return design.with_groups(data["groups"]) if data.get("groups") else design

    def replace(self, **changes) -> Design:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """The fields as a dict of floats (n_springs as int), in SI; with more than one spring group also
        ``"groups"``: every group's :meth:`SpringGroup.to_dict` (the flat spring keys are the first group's)."""
        out: dict[str, Any] = {name: float(getattr(self, name)) for name in DESIGN_VECTOR_FIELDS}
        out["n_springs"] = int(round(out["n_springs"]))
        if self.more_groups:
            out["groups"] = [g.to_dict() for g in self.groups]
        return out


#: The fields packed by :func:`design_vector`, in order (every field of Design but the groups after the first,
#: which follow them, :data:`GROUP_FIELDS` each).
DESIGN_VECTOR_FIELDS = tuple(f.name for f in dataclasses.fields(Design) if f.name != "more_groups")


def vector_size(n_groups: int = 1) -> int:
    """The length of the design vector of a design of ``n_groups`` spring groups."""
    return len(DESIGN_VECTOR_FIELDS) + (n_groups - 1) * len(GROUP_FIELDS)


def design_values(design: Design) -> list:
    """The design vector's entries, in order (floats or symbols)."""
    out = [getattr(design, name) for name in DESIGN_VECTOR_FIELDS]
    for g in design.more_groups:
        out.extend(getattr(g, name) for name in GROUP_FIELDS)
    return out


def design_vector(design: Design):
    """Pack a design into a CasADi column (SX if any field is symbolic, else DM)."""
    return ca.vertcat(*design_values(design))


def design_from_vector(p, n_groups: int = 1) -> Design:
    """Unpack a column made by :func:`design_vector` (symbolic or numeric) of ``n_groups`` spring groups."""
    base = len(DESIGN_VECTOR_FIELDS)
    more = tuple(
        SpringGroup(**{name: p[base + j * len(GROUP_FIELDS) + i] for i, name in enumerate(GROUP_FIELDS)})
        for j in range(n_groups - 1)
    )
    return Design(**{name: p[i] for i, name in enumerate(DESIGN_VECTOR_FIELDS)}, more_groups=more)


#: The mechanism's own parameters (one value for every group).
SHARED_PARAMETERS = ("T_prime", "q_st", "d", "L_tor")
_SUFFIXED = re.compile(r"^(?P<base>[A-Za-z_0-9]+?)_(?P<group>[0-9]+)$")


def split_parameter(name: str) -> tuple:
    """``(base, group)`` of a per-group parameter name (``"e_2"`` -> ``("e", 2)``, ``"l_st_1"`` ->
    ``("l_st", 1)``); ``(name, None)`` for a name without a group number."""
    m = _SUFFIXED.match(name)
    if m is None or name in SHARED_PARAMETERS or name in GROUP_PARAMETERS:
        return name, None
    return m["base"], int(m["group"])


def group_parameter(base: str, group: int) -> str:
    """The name of group ``group``'s (1-based) value of ``base``: ``e_2``."""
    return f"{base}_{group}"


def design_of(values, counts, R, default_phi=0.0) -> Design:
    """The design of parameter values by name (floats or symbols): the shared names (``T_prime``, ``q_st``, ``d``,
    ``L_tor``), and for each per-group parameter either its shared name (``e``: every group) or one name per
    group (``e_1``, ``e_2``); ``counts``: the springs of each group; ``phi`` defaults to ``default_phi``."""
    counts = tuple(counts)

    def of_group(base: str, g: int):
        name = group_parameter(base, g)
        if name in values:
            return values[name]
        if base in values:
            return values[base]
        if base == "phi":
            return default_phi
        raise KeyError(f"{base} (or {name})")

    groups = [
        SpringGroup(counts[g - 1], *(of_group(base, g) for base in GROUP_PARAMETERS)) for g in range(1, len(counts) + 1)
    ]
    base = Design(
        T_prime=values["T_prime"],
        q_st=values["q_st"],
        k=0,
        l0=0,
        l_st=0,
        e=0,
        r=0,
        d=values["d"],
        L_tor=values["L_tor"],
        R=R,
    )
    return base.with_groups(groups)


def groups_of(design: Design) -> int:
    """The number of spring groups of a design (the key of the compiled functions of its size)."""
    return 1 + len(design.more_groups)
