"""What the URDF and MJCF writers share: names handed out once, numbers and comments as XML
text.

Examples
--------
>>> names = UniqueNames({"world"})
>>> names("world"), names("link"), names("link")
('world_2', 'link', 'link_2')
>>> float_text(-0.0), float_text(0.1), comment_text("a -- b")
('0.0', '0.1', 'a - - b')
"""

from __future__ import annotations

__all__ = ["UniqueNames", "comment_text", "float_text"]


class UniqueNames:
    """Hands out names, each once: a name already given (or reserved) gets ``_2``, ``_3``..."""

    def __init__(self, reserved: set[str] | None = None) -> None:
        self.used: set[str] = set(reserved or ())

    def __call__(self, wanted: str) -> str:
        name, k = wanted, 1
        while name in self.used:
            k += 1
            name = f"{wanted}_{k}"
        self.used.add(name)
        return name


def float_text(value) -> str:
    """The shortest decimal that reads back to the float nearest ``value`` (no ``-0.0``)."""
    return repr(float(value) + 0.0)


def comment_text(text: str) -> str:
    """``text`` fit for an XML comment, which may not hold ``--``."""
    return text.replace("--", "- -")
