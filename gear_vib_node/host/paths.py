"""Paths the user names for outputs: where their missing folders would go."""

from __future__ import annotations

from pathlib import Path


def existing_folder(path: Path) -> Path:
    """The nearest folder of ``path`` that exists (where its missing folders would go)."""
    folder = Path(path).parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    return folder
