"""Plane textures: :data:`TEXTURE_SOURCES` (``textures.kind``) and :data:`PROCEDURAL_KINDS`
(``textures.procedural_kinds``). Every module of this package is imported here, so that a source or kind defined
in a new module registers itself."""

from posenet_lab.registry import import_submodules

from .procedural import PROCEDURAL_KINDS
from .sources import (
    TEXTURE_SOURCES,
    EmbeddedTextures,
    FolderTextures,
    Texture,
    UnreadableTexture,
    build_texture_source,
    load_grey,
    scan_folder,
)

import_submodules(__name__)

__all__ = [
    "PROCEDURAL_KINDS",
    "TEXTURE_SOURCES",
    "EmbeddedTextures",
    "FolderTextures",
    "Texture",
    "UnreadableTexture",
    "build_texture_source",
    "load_grey",
    "scan_folder",
]
