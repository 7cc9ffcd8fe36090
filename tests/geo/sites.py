"""Sites the geo and vehicle tests share: a 450 m square near Zurich with a square hole."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

#: The boundary, [lon, lat], counterclockwise.
SQUARE = [[8.540, 47.370], [8.546, 47.370], [8.546, 47.374], [8.540, 47.374], [8.540, 47.370]]
#: A no-go area east of the middle.
HOLE = [
    [8.5435, 47.3715],
    [8.5445, 47.3715],
    [8.5445, 47.3725],
    [8.5435, 47.3725],
    [8.5435, 47.3715],
]


def polygon(holes: bool = True) -> dict[str, Any]:
    """The site as a GeoJSON Polygon."""
    return {"type": "Polygon", "coordinates": [SQUARE, HOLE] if holes else [SQUARE]}


def write_site(path: Path, holes: bool = True) -> Path:
    """The site as a GeoJSON file (a Feature)."""
    feature = {"type": "Feature", "properties": {"name": "test"}, "geometry": polygon(holes)}
    path.write_text(json.dumps(feature))
    return path


def config(site: Any, **workspace: Any) -> dict[str, Any]:
    """A one-robot RW MaxVar study on ``site`` (a path or a mapping)."""
    return {
        "name": "site",
        "seed": 3,
        "workspace": {
            "site": str(site) if isinstance(site, Path) else site,
            "spacing": 25,
            **workspace,
        },
        "sweep": {"scenarios": ["RW"], "variants": ["MaxVar"]},
        "scenarios": {
            "RW": {"team": {"starts": [[-100, -100]]}, "opening": {"samples": 3, "step": 30}}
        },
    }
