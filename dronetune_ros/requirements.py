"""The PyPI packages dronetune_ros needs (requirements.txt, declared through setup.py), checked when a
command or node starts: a missing one stops it before any work, with the pip command that installs it,
not hours into a tuning (``control`` is first imported when the chosen gains' margins are computed)."""
from __future__ import annotations

import re
import sys
from importlib import metadata


def missing() -> list[str]:
    """The requirements of the installed dronetune_ros that no installed distribution satisfies by name."""
    try:
        wanted = metadata.requires('dronetune_ros') or []
    except metadata.PackageNotFoundError:   # a source tree run without an install: nothing to check against
        return []
    gone = []
    for requirement in wanted:
        if 'extra ==' in requirement:
            continue
        try:
            metadata.version(re.split(r'[<>=!~;\[ ]', requirement, maxsplit=1)[0])
        except metadata.PackageNotFoundError:
            gone.append(requirement.split(';')[0].strip())
    return gone


def check(program: str) -> None:
    """Exit 2 with one line naming the missing packages and how to install them."""
    gone = missing()
    if gone:
        print(f'{program}: error: missing Python packages: {", ".join(gone)}; install them with '
              f'python3 -m pip install {" ".join(repr(g) if any(c in g for c in "<>=") else g for g in gone)} '
              '(in a ROS 2 workspace: python3 -m pip install -r src/dronetune_ros/requirements.txt)', file=sys.stderr)
        raise SystemExit(2)
