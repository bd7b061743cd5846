"""Group membership as lint models it: type lists, and overlap decided (True/False) or left open (None)."""

from __future__ import annotations

import pytest

from shakerdeck.deckcheck.groups import Groups, type_list


@pytest.mark.parametrize(
    ("words", "ntypes", "expect"),
    [
        (("1", "3"), 4, {1, 3}),
        (("2*",), 4, {2, 3, 4}),
        (("*2",), 4, {1, 2}),
        (("1:3",), None, {1, 2, 3}),
        (("<>", "2", "3"), 5, {2, 3}),
        (("<", "3"), 5, {1, 2}),
        ((">=", "4"), 5, {4, 5}),
        (("2*",), None, None),  # open range, number of types unknown
        (("v_t",), 4, None),
    ],
)
def test_type_list(words: tuple[str, ...], ntypes: int | None, expect: set[int] | None) -> None:
    got = type_list(words, ntypes)
    assert (None if got is None else set(got)) == expect


def deck_groups(*commands: str, ntypes: int | None = 3) -> Groups:
    """Groups after the given ``group ...`` commands."""
    words = [tuple(c.split()) for c in commands]
    groups = Groups(region_bits=sum(1 for w in words if w[2] == "region"), ntypes=ntypes)
    for w in words:
        groups.define(w)
    return groups


def overlap(groups: Groups, a: str, b: str) -> bool | None:
    ga, gb = groups.get(a), groups.get(b)
    assert ga is not None and gb is not None
    assert groups.overlap(ga, gb) is groups.overlap(gb, ga)  # symmetric
    return groups.overlap(ga, gb)


def test_types_decide_overlap() -> None:
    g = deck_groups("group a type 1", "group b type 2 3", "group c type 3")
    assert overlap(g, "a", "b") is False
    assert overlap(g, "b", "c") is True
    assert overlap(g, "a", "all") is True
    assert overlap(g, "a", "a") is True


def test_region_groups() -> None:
    g = deck_groups(
        "group low region r1",
        "group high region r2",
        "group t1 type 1",
        "group lowt1 intersect low t1",
        "group rest subtract all low",
        "group both union low high",
    )
    assert overlap(g, "low", "all") is True  # within all (a group a fix uses has atoms)
    assert overlap(g, "low", "high") is None  # two regions: cannot tell
    assert overlap(g, "low", "t1") is None
    assert overlap(g, "lowt1", "low") is True and overlap(g, "lowt1", "t1") is True
    assert overlap(g, "rest", "low") is False and overlap(g, "rest", "lowt1") is False
    assert overlap(g, "both", "high") is True and overlap(g, "both", "rest") is None


def test_union_of_whole_types_covers_a_type_slab() -> None:
    g = deck_groups("group low region r1", "group t1 type 1", "group mix union low t1", "group t12 type 1 2")
    assert overlap(g, "mix", "t12") is True  # both hold every type-1 atom
    assert g.types_of(g.get("t12")) == frozenset({1, 2})  # type: ignore[arg-type]
    assert g.types_of(g.get("mix")) is None  # type: ignore[arg-type]


def test_unknown_membership_still_uses_subtract_and_within() -> None:
    g = deck_groups(
        "group ids id 1:10", "group free subtract all ids", "group sub intersect ids all", "group t1 type 1"
    )
    assert overlap(g, "ids", "t1") is None
    assert overlap(g, "free", "ids") is False
    assert overlap(g, "free", "sub") is False  # sub lies within ids
    assert overlap(g, "sub", "ids") is True


def test_group_commands_add_atoms_and_delete_clear() -> None:
    g = deck_groups("group a type 1", "group a type 2", "group b type 2")
    assert overlap(g, "a", "b") is True
    g.define(("group", "a", "clear"))
    assert overlap(g, "a", "b") is False
    g.define(("group", "a", "delete"))
    assert g.get("a") is None


def test_unknown_number_of_types() -> None:
    g = deck_groups("group a type 1", "group low region r1", "group rest subtract all low", ntypes=None)
    assert overlap(g, "a", "all") is True  # within all, even if its types are unknown
    assert overlap(g, "a", "low") is None
    assert overlap(g, "rest", "low") is False
