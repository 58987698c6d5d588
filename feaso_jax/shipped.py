"""The files that travel inside the package: the pitch model, the shipped experiment configs,
evolved strategies and example teams. Their sources are the repository's ``assets/``,
``experiments/``, ``strategies/`` and ``examples/`` (``feaso_jax/assets`` etc. link to them; a
wheel holds copies), so a wheel installed anywhere plays matches, runs ``feaso evolve --config
paper`` and plays ``examples/wall_team.py:WALL`` without a checkout.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).parent
MODEL = ROOT / "assets" / "soccer_field.xml"
"""The MJCF model of the pitch."""
KINDS = {"config": ("experiments", ".toml"), "strategy": ("strategies", ".json")}


def names(kind: str) -> list[str]:
    """The shipped configs or strategies, by name (their file names without the suffix)."""
    folder, suffix = KINDS[kind]
    return sorted(p.name[: -len(suffix)] for p in (ROOT / folder).glob("*" + suffix))


def resolve(text: str, kind: str) -> Path:
    """``text`` as a path, or the shipped file of that name when ``text`` is a bare name (no
    folder, no suffix) that is not a file here: ``--config paper``, ``--strategy robust-direct``."""
    folder, suffix = KINDS[kind]
    path = Path(text)
    if (
        not path.exists()
        and path.name == text
        and not text.endswith(suffix)
        and (ROOT / folder / (text + suffix)).is_file()
    ):
        return ROOT / folder / (text + suffix)
    return path


def team_file(path: Path) -> Path:
    """A team file's path, or the shipped example of that name when ``path`` is
    ``examples/NAME.py`` and no such file is here (the docs' examples, from a wheel)."""
    path = Path(path)
    if (
        not path.exists()
        and len(path.parts) == 2
        and path.parts[0] == "examples"
        and (ROOT / path).is_file()
    ):
        return ROOT / path
    return path
