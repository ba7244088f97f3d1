"""The object ontology: OWL classes read from Turtle with rdflib, Wu-Palmer similarity between them.

The shipped ``rules/ontologies/objects.ttl`` holds handles and tableware; more Turtle files come
from ``$EXECPLAIN_ONTOLOGY`` (paths separated by ``os.pathsep``) or an explicit argument and are
merged into one class hierarchy (``rdfs:subClassOf`` between named ``owl:Class``es). An object
name maps to a class by spelling (``oven_handle`` -> ``OvenHandle``) or by an ``rdfs:label``.
Similarity follows the authors' IROS 2021 follow-up: Wu-Palmer, 2 depth(lca) / (depth1 + depth2),
with every root under an implicit ``owl:Thing`` of depth 1.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property, lru_cache
from importlib import resources
from pathlib import Path

from .errors import ExecplainError

__all__ = ["Ontology", "OntologyError", "load_ontology", "default_ontology_paths", "class_name_of", "THING"]

THING = "Thing"
_ENV = "EXECPLAIN_ONTOLOGY"


class OntologyError(ExecplainError):
    """An ontology file cannot be read or is inconsistent, or an object maps to no class."""


def class_name_of(object_name: str) -> str:
    """The class an object name spells: ``oven_handle`` -> ``OvenHandle``, ``cup`` -> ``Cup``."""
    return "".join(part[:1].upper() + part[1:] for part in object_name.split("_") if part)


@dataclass(frozen=True)
class Ontology:
    """A class hierarchy: each class's direct parents, the labels naming objects, the source files."""

    parents: Mapping[str, tuple[str, ...]]
    labels: Mapping[str, str]  # lower-case label -> class
    sources: tuple[str, ...] = ()

    @cached_property
    def _by_lower(self) -> dict[str, str]:
        return {c.lower(): c for c in self.parents}

    @cached_property
    def depths(self) -> dict[str, int]:
        """Depth of every class: 1 + the shortest path up to the implicit root (owl:Thing = 1)."""
        depth: dict[str, int] = {THING: 1}

        def visit(c: str, trail: tuple[str, ...]) -> int:
            if c in depth:
                return depth[c]
            if c in trail:
                raise OntologyError(
                    f"{', '.join(self.sources)}: rdfs:subClassOf cycle through {' -> '.join(trail + (c,))}", field="ontology"
                )
            ups = self.parents.get(c, ())
            depth[c] = 1 + min((visit(u, trail + (c,)) for u in ups), default=1)
            return depth[c]

        for c in sorted(self.parents):
            visit(c, ())
        return depth

    def ancestors(self, cls: str) -> frozenset[str]:
        """The class itself, all its ancestors and the root."""
        seen, todo = {cls}, [cls]
        while todo:
            for up in self.parents.get(todo.pop(), ()):
                if up not in seen:
                    seen.add(up)
                    todo.append(up)
        return frozenset(seen | {THING})

    def classify(self, object_name: str) -> str:
        """The class of an object: an rdfs:label equal to the name, else the name's spelling."""
        if not isinstance(object_name, str) or not object_name:
            raise OntologyError(f"expected an object name, got {object_name!r}", field="object")
        label = self.labels.get(object_name.lower())
        if label is not None:
            return label
        cls = self._by_lower.get(class_name_of(object_name).lower())
        if cls is None:
            raise OntologyError(
                f"object {object_name!r} maps to no class of the ontology (expected a class {class_name_of(object_name)!r} "
                f"or an rdfs:label {object_name!r}; sources: {', '.join(self.sources) or 'none'})",
                field="object",
            )
        return cls

    def lowest_common_ancestor(self, a: str, b: str) -> str:
        """The deepest class that is an ancestor of both (ties broken by name)."""
        common = self.ancestors(a) & self.ancestors(b)
        depths = self.depths
        return max(sorted(common), key=lambda c: depths[c])

    def similarity(self, a: str, b: str) -> float:
        """Wu-Palmer similarity of two classes, in (0, 1]; 1 iff a == b."""
        for c in (a, b):
            if c not in self.parents:
                raise OntologyError(f"unknown class {c!r}", field="class")
        if a == b:
            return 1.0
        d = self.depths
        return 2.0 * d[self.lowest_common_ancestor(a, b)] / (d[a] + d[b])

    def relation(self, target: str, other: str) -> str:
        """How ``other`` stands to ``target`` in the hierarchy, in the authors' words."""
        if other == target:
            return "same class"
        if other in self.ancestors(target):
            return "ancestor"
        if target in self.ancestors(other):
            return "descendant"
        if set(self.parents.get(target, ())) & set(self.parents.get(other, ())):
            return "sibling"
        return f"related through {self.lowest_common_ancestor(target, other)}"


def default_ontology_paths() -> list[Path]:
    """The shipped ontology, then the files (or folders of .ttl files) in ``$EXECPLAIN_ONTOLOGY``."""
    paths = [Path(str(resources.files("execplain.rules") / "ontologies" / "objects.ttl"))]
    for entry in os.environ.get(_ENV, "").split(os.pathsep):
        if entry:
            p = Path(entry)
            paths.extend(sorted(p.glob("*.ttl")) if p.is_dir() else [p])
    return paths


def _parse(path: Path) -> tuple[dict[str, set[str]], dict[str, str]]:
    """Classes with their named parents, and labels, of one Turtle file."""
    # deferred: rdflib loads only when an ontology is read
    import rdflib
    from rdflib.namespace import OWL, RDF, RDFS

    if not path.is_file():
        raise OntologyError(f"{path}: no such ontology file", field="ontology")
    graph = rdflib.Graph()
    try:
        graph.parse(str(path), format="turtle")
    except Exception as exc:  # rdflib raises parser-specific types (BadSyntax, ParserError, ...)
        why, line = getattr(exc, "_why", None), getattr(exc, "lines", None)
        if why is not None and line is not None:  # rdflib's BadSyntax: say where and why, not the raw buffer
            detail = f"line {int(line) + 1}: {why}"
        else:
            detail = " ".join(str(exc).split()) or type(exc).__name__
        raise OntologyError(f"{path}: not valid Turtle: {detail}", field="ontology") from None

    def local(node: object) -> str:
        text = str(node)
        name = text.rsplit("#", 1)[-1].rsplit("/", 1)[-1]
        if not name or not name[0].isalpha() or not all(ch.isalnum() or ch == "_" for ch in name):
            raise OntologyError(f"{path}: class IRI {text!r} has no usable local name", field="ontology")
        return name

    parents: dict[str, set[str]] = {}
    for cls in graph.subjects(RDF.type, OWL.Class):
        if isinstance(cls, rdflib.URIRef):
            parents.setdefault(local(cls), set())
    for child, parent in graph.subject_objects(RDFS.subClassOf):
        if not isinstance(child, rdflib.URIRef) or not isinstance(parent, rdflib.URIRef):
            continue  # restrictions (blank nodes) say nothing about the named hierarchy
        if parent == OWL.Thing:
            parents.setdefault(local(child), set())
            continue
        parents.setdefault(local(child), set()).add(local(parent))
        parents.setdefault(local(parent), set())
    labels: dict[str, str] = {}
    for cls, label in graph.subject_objects(RDFS.label):
        if isinstance(cls, rdflib.URIRef) and local(cls) in parents:
            if not isinstance(label, rdflib.Literal):
                raise OntologyError(f"{path}: rdfs:label of {local(cls)} must be a literal", field="ontology")
            labels[str(label).lower()] = local(cls)
    if not parents:
        raise OntologyError(f"{path}: no owl:Class found", field="ontology")
    return parents, labels


def load_ontology(paths: Sequence[str | Path] | None = None, *, include_default: bool = True) -> Ontology:
    """Merge Turtle files into one :class:`Ontology`; the default holds the shipped file and
    ``$EXECPLAIN_ONTOLOGY``; ``paths`` adds more. Raises OntologyError naming the file and problem."""
    files: list[Path] = default_ontology_paths() if include_default else []
    files += [Path(p) for p in (paths or [])]
    stamps = tuple((str(f), *_stamp(f)) for f in files)
    return _load_cached(stamps)


def _stamp(path: Path) -> tuple[int, int]:
    """(mtime_ns, size): a file edited in place is read again, an unchanged one comes from the cache."""
    try:
        st = path.stat()
    except OSError:
        return (-1, -1)
    return (st.st_mtime_ns, st.st_size)


@lru_cache(maxsize=16)
def _load_cached(stamps: tuple[tuple[str, int, int], ...]) -> Ontology:
    return _load(tuple(s[0] for s in stamps))


def _load(files: Iterable[str]) -> Ontology:
    parents: dict[str, set[str]] = {}
    labels: dict[str, str] = {}
    owner: dict[str, str] = {}
    sources = tuple(files)
    for f in sources:
        ps, ls = _parse(Path(f))
        for c, ups in ps.items():
            parents.setdefault(c, set()).update(ups)
        for label, c in ls.items():
            if label in labels and labels[label] != c:
                raise OntologyError(f"{f}: label {label!r} names {c} but {owner[label]} gave it to {labels[label]}", field="ontology")
            labels[label], owner[label] = c, f
    onto = Ontology({c: tuple(sorted(u)) for c, u in sorted(parents.items())}, labels, sources)
    onto.depths  # noqa: B018 -- raises on a cycle now, not at first use
    return onto
