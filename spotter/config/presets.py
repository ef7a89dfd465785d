"""Presets: measured settings as data, `spotter/presets/<skill>/<name>.toml` over `<skill>/_base.toml`.

A preset file is a partial run tree. `extends = ["walk/kxr", ...]` lays other presets under it (default: its
skill's `_base`). `SKILL/ROBOT` without a file of that name is the skill's base on that built-in robot, and
`SKILL` with `--robot R` takes `SKILL/R` when there is such a file (the robot's measured settings).
"""

from __future__ import annotations

from pathlib import Path

from spotter.config.tree import ConfigError, read_toml

PRESET_DIR = Path(__file__).resolve().parent.parent / "presets"
BASE = "_base"
DEFAULT_ROBOT = "kxr"  # the robot of a run that names none


def _file(name: str) -> Path:
    return PRESET_DIR / f"{name}.toml"


def skills() -> list[str]:
    return sorted(p.name for p in PRESET_DIR.iterdir() if (p / f"{BASE}.toml").is_file())


def available() -> list[str]:
    """Every preset name: SKILL (its base) and SKILL/NAME."""
    names = []
    for skill in skills():
        names.append(skill)
        names += [f"{skill}/{p.stem}" for p in sorted((PRESET_DIR / skill).glob("*.toml")) if p.stem != BASE]
    return names


def pick(preset: str, robot: str | None) -> str:
    """The preset a command means: `SKILL/NAME` as given; `SKILL/base`: the skill's base alone, whatever the
    robot; `SKILL` with a built-in robot that has its own file of that skill: that file; else the skill's base."""
    from spotter.robots import BUILTIN

    robot = robot or DEFAULT_ROBOT
    skill, _, name = preset.partition("/")
    if skill not in skills():
        raise ConfigError(f"unknown preset {preset!r}; skills: {', '.join(skills())} (spotter presets lists all)")
    if name == "base":
        return f"{skill}/{BASE}"
    if name:
        if not _file(preset).is_file() and name not in BUILTIN:
            raise ConfigError(f"no preset {preset!r}; presets of {skill}: {', '.join(of_skill(skill))}")
        return preset
    if robot in BUILTIN and _file(f"{skill}/{robot}").is_file():
        return f"{skill}/{robot}"
    return skill


def of_skill(skill: str) -> list[str]:
    return [n for n in available() if n.split("/")[0] == skill]


def layers(preset: str) -> list[dict]:
    """The partial trees of `preset`, lowest first (its extends chain, then itself). A file reached twice is laid
    once, where it is first reached (`walk_clock/kxr` extends `walk/kxr` and `walk_clock`, both over `walk`: the
    walk's base must not be laid again over kxr's file)."""
    laid: list[tuple[str, dict]] = []
    for name, data in _chain(preset, ()):
        if name is None or name not in (n for n, _ in laid):
            laid.append((name, data))
    return [data for _, data in laid]


def _chain(preset: str, seen: tuple[str, ...]) -> list[tuple[str | None, dict]]:
    """(file, partial tree) of `preset` and everything below it, lowest first, repeats included."""
    if preset in seen:
        raise ConfigError(f"preset {preset!r} extends itself ({' -> '.join(seen + (preset,))})")
    skill, _, name = preset.partition("/")
    name = name or BASE
    path = _file(f"{skill}/{name}")
    if not path.is_file():  # SKILL/ROBOT without its own file: the base on that robot
        return _chain(skill, seen + (preset,)) + [(None, {"robot": {"name": name}})]
    data = read_toml(path)
    extends = data.pop("extends", None)
    if extends is None:
        extends = [] if name == BASE else [skill]
    if isinstance(extends, str):
        extends = [extends]
    below: list[tuple[str | None, dict]] = []
    for other in extends:
        below += _chain(other, seen + (preset,))
    return below + [(f"{skill}/{name}", data)]


def describe(preset: str) -> str:
    """The first comment line of a preset file (what it is), for `spotter presets`."""
    skill, _, name = preset.partition("/")
    path = _file(f"{skill}/{name or BASE}")
    if not path.is_file():
        return ""
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            return line.lstrip("# ").strip()
    return ""
