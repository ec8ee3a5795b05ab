"""A tree of links joined by joints, and the serial chain chosen in it: shared by URDF and MJCF.

A file describes a tree (URDF links, MJCF bodies); robomodel models one chain of it, from a
``base`` to a ``tip``. :class:`LinkTree` checks that the edges form one tree, finds the path
between two of its links, and chooses the tip when there is only one chain below the base,
or says where the tree branches and which tips there are.

Examples
--------
>>> tree = LinkTree(
...     ["base", "upper", "hand", "finger"],
...     [Edge("shoulder", "base", "upper", True), Edge("wrist", "upper", "hand", True),
...      Edge("glue", "hand", "finger", False)],
...     source="arm.xml", noun="body", form="MJCF",
... )
>>> tree.root, tree.default_tip("base")
('base', 'hand')
>>> [e.name for e in tree.path("base", "finger")]
['shoulder', 'wrist', 'glue']
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from robomodel.description.expressions import did_you_mean
from robomodel.description.validation import Mistakes, RobotFileError

__all__ = ["Edge", "LinkTree"]


@dataclass(frozen=True)
class Edge:
    """A joint of the tree: ``child`` hangs below ``parent``; ``moving`` unless it is fixed."""

    name: str
    parent: str
    child: str
    moving: bool


class LinkTree:
    """Links (``noun``: "link" for URDF, "body" for MJCF) and the edges joining them.

    Parameters
    ----------
    links
        Every link's name, in the file's order.
    edges
        One per joint; a link has at most one parent edge.
    source
        The file's name, for messages.
    noun
        What the file calls a link.
    form
        The file's format ("URDF", "MJCF"), for messages.

    Raises
    ------
    RobotFileError
        Edges naming a missing link, a link with two parents, several roots or a cycle.
    """

    def __init__(
        self, links: Iterable[str], edges: Iterable[Edge], source: str, noun: str, form: str
    ):
        self.links = list(links)
        self.source, self.noun = source, noun
        self.nouns = f"{noun[:-1]}ies" if noun.endswith("y") else f"{noun}s"
        mistakes = Mistakes()
        self.parent_edge: dict[str, Edge] = {}
        self.children: dict[str, list[Edge]] = {name: [] for name in self.links}
        for e in edges:
            with mistakes.check():
                for end in (e.parent, e.child):
                    if end not in self.children:
                        hint = did_you_mean(end, self.links)
                        raise RobotFileError(
                            f"{source}: joint '{e.name}': no {noun} '{end[:60]}'{hint}"
                        )
                if e.child in self.parent_edge:
                    first = self.parent_edge[e.child].name
                    raise RobotFileError(
                        f"{source}: joint '{e.name}': {noun} '{e.child}' is already the child "
                        f"of joint '{first}': a closed chain, which robomodel does not model"
                    )
                self.parent_edge[e.child] = e
                self.children[e.parent].append(e)
        mistakes.raise_any()
        if not self.links:
            raise RobotFileError(f"{source}: no <{noun}> elements: not a robot")
        roots = [name for name in self.links if name not in self.parent_edge]
        if len(roots) != 1:
            what = ", ".join(roots[:8]) if roots else "none: the joints form a cycle"
            raise RobotFileError(f"{source}: a {form} tree has one root {noun}; found {what}")
        self.root = roots[0]
        reached, stack = {self.root}, [self.root]
        while stack:  # every link must hang below the root: a loop elsewhere never ends
            for e in self.children[stack.pop()]:
                if e.child not in reached:
                    reached.add(e.child)
                    stack.append(e.child)
        stray = [name for name in self.links if name not in reached]
        if stray:
            cycle = sorted(e.name for e in self.parent_edge.values() if e.child in stray)
            raise RobotFileError(
                f"{source}: {self.nouns} {', '.join(stray[:6])} do not hang below the root "
                f"'{self.root}': joints {', '.join(cycle[:6])} form a closed loop"
            )

    def checked(self, name: str | None, argument: str) -> str:
        """``name`` if the tree has it; otherwise one line with a near miss or the names."""
        if name not in self.children:
            hint = did_you_mean(str(name), self.links)
            if not hint:  # no near miss: say what there is (the chain's ends first)
                names = sorted(self.links, key=lambda k: bool(self.children[k]))
                more = f" … ({len(names)} in all)" if len(names) > 12 else ""
                hint = f"; its {self.nouns}: {', '.join(names[:12])}{more}"
            raise RobotFileError(
                f"{self.source}: no {self.noun} '{str(name)[:60]}'{hint}", argument=argument
            )
        return name

    def path(self, base: str, tip: str) -> list[Edge]:
        """The edges from ``base`` down to ``tip``."""
        out: list[Edge] = []
        link = tip
        while link != base:
            if link not in self.parent_edge:
                raise RobotFileError(
                    f"{self.source}: {self.noun} '{tip}' does not hang below the base '{base}'",
                    argument="tip",
                )
            edge = self.parent_edge[link]
            out.append(edge)
            link = edge.parent
        return out[::-1]

    def leaves(self, base: str) -> list[str]:
        """The links below ``base`` that carry nothing, in depth-first file order."""
        out, stack = [], [base]
        while stack:
            link = stack.pop()
            kids = self.children[link]
            if not kids:
                out.append(link)
            stack.extend(e.child for e in reversed(kids))
        return out

    def default_tip(self, base: str) -> str:
        """The end of the only chain below ``base``: the child of the last moving joint.

        Leaves hung on by fixed joints alone (UR's ``base``, ``tool0``) are not branches.
        """
        chains: dict[tuple[str, ...], list[str]] = {}
        for leaf in self.leaves(base):
            moving = tuple(e.name for e in self.path(base, leaf) if e.moving)
            chains.setdefault(moving, []).append(leaf)
        longest = [m for m in chains if not any(o[: len(m)] == m and o != m for o in chains)]
        edges = {e.name: e for e in self.parent_edge.values()}
        if len(longest) == 1:
            (moving,) = longest
            if not moving:
                raise RobotFileError(f"{self.source}: no moving joint below {self.noun} '{base}'")
            return edges[moving[-1]].child
        tips = sorted((chains[m][0], len(m)) for m in longest)
        listed = ", ".join(f"{t} ({k} joints)" for t, k in tips[:12])
        if len(tips) > 12:
            listed += f", … ({len(tips)} tips in all)"
        shared = 0
        while all(len(m) > shared and m[shared] == longest[0][shared] for m in longest):
            shared += 1
        leaving = {edges[m[shared]].parent for m in longest if len(m) > shared}
        last = edges[longest[0][shared - 1]].child if shared else base
        parted = leaving.pop() if len(leaving) == 1 else last  # where the branches leave
        raise RobotFileError(
            f"{self.source}: the tree branches at {self.noun} '{parted}'; choose the chain's "
            f"end: {listed}, or '{parted}' itself",
            argument="tip",
        )
