"""Which signal of the compared file is which signal of the reference.

In order (docs/comparing.md):

1. ``--map OLD=NEW`` renames signals of the compared file (``*`` and ``?`` carry over);
2. the same normalised name (names.normalise) is the same signal;
3. a file named after an instance of the other file (libcosim writes one file per instance,
   ``plant.csv`` or ``plant_<date>_<time>.csv``) has its bare names read as that instance's:
   ``q[1]`` in ``plant.csv`` is ``plant.q[1]``;
4. otherwise one name's components are the tail of the other's: ``model.root.plant.q[1]`` and
   ``plant.q[1]``, or ``q[1]`` and ``plant.q[1]``. The longest such tail wins; a tie is ambiguous:
   reported, not guessed;
5. ``--signals PATTERN`` keeps the pairs whose reference or compared name matches a pattern.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from ...errors import PpcCosimError
from .names import Pattern, any_match, components

__all__ = ["Pair", "Matching", "parse_maps", "match_signals"]


@dataclass(frozen=True)
class Pair:
    """A reference signal and the compared file's signal taken for it, and by which rule."""

    reference: str
    other: str
    how: str


@dataclass
class Matching:
    """The pairs, and what is left on either side."""

    pairs: list[Pair]
    only_reference: list[str]
    only_other: list[str]
    ambiguous: dict[str, list[str]] = field(default_factory=dict)


def parse_maps(texts: Sequence[str] | None) -> list[tuple[Pattern, str]]:
    """``--map OLD=NEW`` values as (pattern, template); PpcCosimError if one has no ``=``."""
    maps = []
    for text in texts or ():
        old, sep, new = text.partition("=")
        if not sep or not old or not new:
            raise PpcCosimError(f"--map {text!r}: expected OLD=NEW, e.g. --map 'q[*]=plant.q[*]'")
        maps.append((Pattern(old), new))
    return maps


def _renamed(names: Sequence[str], maps: Sequence[tuple[Pattern, str]]) -> dict[str, str]:
    renamed = {}
    for name in names:
        for pattern, template in maps:
            new = pattern.substitute(template, name)
            if new is not None:
                renamed[name] = new
                break
    return renamed


def _tail_score(a: tuple[str, ...], b: tuple[str, ...]) -> int:
    """len of the shorter tuple if it is the tail of the longer, else 0."""
    n = min(len(a), len(b))
    return n if n and a[-n:] == b[-n:] else 0


def _instances(names: Sequence[str]) -> set[str]:
    """The components just before the variable: ``model.root.plant.q[1]`` -> plant."""
    return {parts[-2] for parts in map(components, names) if len(parts) > 1}


def _qualified(names: Sequence[str], hint: str, instances: set[str]) -> dict[str, str]:
    """Bare names of a file named after an instance of the other file, as that instance's."""
    if not hint or hint not in instances:
        return {}
    return {name: f"{hint}.{name}" for name in names if len(components(name)) == 1}


class _TailMatcher:
    def __init__(self, reference: Sequence[str]) -> None:
        self.parts = {name: components(name) for name in reference}
        self.by_leaf: dict[str, list[str]] = defaultdict(list)
        for name, parts in self.parts.items():
            if parts:
                self.by_leaf[parts[-1]].append(name)

    def candidates(self, other: str, free: set[str]) -> list[str]:
        """The reference names of which ``other`` is the longest tail, or that are its tail."""
        mine = components(other)
        if not mine:
            return []
        scored = [(_tail_score(self.parts[r], mine), r) for r in self.by_leaf.get(mine[-1], []) if r in free]
        best = max((s for s, _ in scored), default=0)
        return [r for s, r in scored if s == best] if best else []


def _pair_up(
    reference: Mapping[str, str],
    other: Mapping[str, str],
    renamed: Mapping[str, str],
    rules: Mapping[str, str],
) -> tuple[list[Pair], list[str], dict[str, list[str]]]:
    """Pairs by the same (renamed) name, then by tails; and the unmatched and ambiguous names of ``other``."""
    free = set(reference)
    pairs: list[Pair] = []
    waiting: list[str] = []
    for name, header in other.items():
        target = renamed.get(name, name)
        if target in free:
            how = (
                rules.get(name)
                or rules.get(target)
                or ("same name" if header == reference[target] else "normalised name")
            )
            pairs.append(Pair(target, name, how))
            free.discard(target)
        else:
            waiting.append(name)
    matcher = _TailMatcher(list(reference))
    proposals: dict[str, list[str]] = defaultdict(list)
    ambiguous: dict[str, list[str]] = {}
    for name in waiting:
        tied = matcher.candidates(renamed.get(name, name), free)
        if len(tied) == 1:
            proposals[tied[0]].append(name)
        elif tied:
            ambiguous[name] = sorted(tied)
    for target, claims in proposals.items():
        if len(claims) == 1:
            pairs.append(Pair(target, claims[0], rules.get(claims[0], "tail of the name")))
        else:
            ambiguous.update({name: [target] for name in claims})
    matched = {p.other for p in pairs}
    return pairs, [n for n in other if n not in matched and n not in ambiguous], ambiguous


def match_signals(
    reference: Mapping[str, str],
    other: Mapping[str, str],
    hints: tuple[str, str] = ("", ""),
    maps: Sequence[tuple[Pattern, str]] = (),
    selection: Sequence[Pattern] = (),
) -> Matching:
    """Pair the signals of ``other`` ({name: header}) with those of ``reference`` (module docstring).

    The pairs name each signal as its own file does.
    """
    hint_ref, hint_other = hints
    ref_as = _qualified(list(reference), hint_ref, _instances(list(other)))
    qualified_ref = {ref_as.get(name, name): header for name, header in reference.items()}
    renamed = _qualified(list(other), hint_other, _instances(list(qualified_ref)))
    rules = dict.fromkeys([*renamed, *ref_as.values()], "instance from the file name")
    mapped = _renamed(list(other), maps)
    renamed.update(mapped)
    rules.update(dict.fromkeys(mapped, "--map"))
    pairs, only_other, ambiguous = _pair_up(qualified_ref, other, renamed, rules)
    own_name = {qualified: name for name, qualified in ref_as.items()}
    pairs = [Pair(own_name.get(p.reference, p.reference), p.other, p.how) for p in pairs]
    ambiguous = {n: [own_name.get(c, c) for c in cands] for n, cands in ambiguous.items()}
    order = {name: i for i, name in enumerate(reference)}
    pairs.sort(key=lambda p: order[p.reference])
    paired = {p.reference for p in pairs}
    only_reference = [n for n in reference if n not in paired]
    if selection:
        pairs = [p for p in pairs if any_match(selection, p.reference) or any_match(selection, p.other)]
        only_reference = [n for n in only_reference if any_match(selection, n)]
        only_other = [n for n in only_other if any_match(selection, n)]
        ambiguous = {n: c for n, c in ambiguous.items() if any_match(selection, n)}
    return Matching(pairs, only_reference, only_other, ambiguous)
