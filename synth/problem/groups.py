"""Spring groups in a problem file (issue 21): ``[springs] groups`` and the per-group keys of ``[design]`` and
``[variables]``.

``[springs] groups = [4, 4]`` gives the springs of each group (each split half at +phi_g, half at -phi_g; one
group is the paper's layout, and ``count`` stays accepted for it). A per-group parameter (``k``, ``l0``,
``l_st``, ``e``, ``r``, ``phi``) is either one value for every group (``e``) or one per group, with the group's
number as a suffix (``e_1``, ``e_2``). The torsion bar's parameters (``T_prime``, ``q_st``, ``d``, ``L_tor``)
are one value for the whole mechanism. With one group, ``e_1`` is ``e``.
"""

from __future__ import annotations

import dataclasses

from synth.model.design import GROUP_PARAMETERS, SHARED_PARAMETERS, group_parameter, split_parameter
from synth.problem.values import shown

#: Most groups of one layout.
MAX_GROUPS = 12


def group_counts(fail, table: dict) -> tuple:
    """The springs of each group from the raw ``[springs]`` table (``groups``, or ``count`` for one group).

    ``fail(key, expected, found)`` raises the one-line error."""
    groups, count = table.get("groups"), table.get("count")
    if groups is None:
        if count is None:
            fail("springs.count", "the number of springs (count), or groups = [n1, n2, ..]", "nothing")
        return (count,)
    if (
        not isinstance(groups, list)
        or not 1 <= len(groups) <= MAX_GROUPS
        or not all(isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 1000 for n in groups)
    ):
        fail(
            "springs.groups",
            f"a list of 1 to {MAX_GROUPS} whole numbers of springs, each 1 to 1000 ([4, 4])",
            shown(groups),
        )
    if count is not None and count != sum(groups):
        fail("springs.count", f"the springs of every group together, {sum(groups)} (springs.groups)", shown(count))
    return tuple(groups)


def normalised_keys(fail, table: dict, section: str, n_groups: int) -> dict:
    """``[design]`` or ``[variables]`` with its per-group keys checked: each names a per-group parameter and a
    group 1..n_groups, and a parameter is given shared or per group, not both. With one group ``e_1`` becomes
    ``e``. Returns the table (a copy when renamed)."""
    out = dict(table)
    for key in list(table):
        base, group = split_parameter(key)
        if group is None:
            continue
        full = f"{section}.{key}"
        if base in SHARED_PARAMETERS:
            fail(full, f"{base} without a group number: the torsion bar's {base} is one value for every group", key)
        if base not in GROUP_PARAMETERS:
            continue  # not a design parameter at all: the unknown-key error names it
        if not 1 <= group <= n_groups:
            fail(
                full,
                f"a group number from 1 to {n_groups} (springs.groups has {n_groups} group"
                f"{'s' if n_groups != 1 else ''})",
                f"group {group}",
            )
        if base in table:
            fail(full, f"{base} for every group, or {base}_1 .. {base}_{n_groups}, not both", f"{base} and {key}")
        if n_groups == 1:
            out[base] = out.pop(key)
    return out


def per_group_schema(schema: dict, n_groups: int) -> dict:
    """A section schema with the per-group keys of ``n_groups`` groups added (each like its base key)."""
    if n_groups == 1:
        return schema
    extra = {
        group_parameter(base, g): schema[base]
        for base in GROUP_PARAMETERS
        if base in schema
        for g in range(1, n_groups + 1)
    }
    return {**schema, **extra}


def per_group_parameters(keys) -> tuple:
    """The per-group parameters (bases) given with a group number among ``keys``, in model order."""
    given = {split_parameter(k)[0] for k in keys if split_parameter(k)[1] is not None}
    return tuple(b for b in GROUP_PARAMETERS if b in given)


#: The ``[springs]`` keys a group may have of its own (``max_load_2``).
SPRING_GROUP_KEYS = ("max_load", "load_window", "max_compression")


def spring_keys(fail, table: dict, n_groups: int) -> dict:
    """``[springs]`` with its per-group keys checked (a known key, a group 1..n_groups; the shared key is the
    others' default, so both may be given); with one group ``max_load_1`` becomes ``max_load``."""
    out = dict(table)
    for key in list(table):
        base, _, number = str(key).rpartition("_")
        if base not in SPRING_GROUP_KEYS or not number.isdigit():
            continue
        group = int(number)
        if not 1 <= group <= n_groups:
            fail(
                f"springs.{key}",
                f"a group number from 1 to {n_groups} (springs.groups has {n_groups} group"
                f"{'s' if n_groups != 1 else ''})",
                f"group {group}",
            )
        if n_groups == 1:
            if base in table:
                fail(f"springs.{key}", f"{base} or {key} (one group), not both", f"{base} and {key}")
            out[base] = out.pop(key)
    return out


def spring_schema(schema: dict, n_groups: int) -> dict:
    """``[springs]``'s schema with the per-group keys of ``n_groups`` groups (each like its base key, optional)."""
    if n_groups == 1:
        return schema
    extra = {}
    for base in SPRING_GROUP_KEYS:
        spec = schema[base]
        for g in range(1, n_groups + 1):
            extra[f"{base}_{g}"] = dataclasses.replace(spec, required=False)
    return {**schema, **extra}
