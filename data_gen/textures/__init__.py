from .sources import (
    EmbeddedTextures,
    FolderTextures,
    Texture,
    UnreadableTexture,
    build_texture_source,
    load_grey,
    scan_folder,
)

__all__ = [
    "EmbeddedTextures",
    "FolderTextures",
    "Texture",
    "UnreadableTexture",
    "build_texture_source",
    "load_grey",
    "scan_folder",
]
