"""Where a flight's results go: one folder per flight, never shared by two flights of the same name."""

from __future__ import annotations

import json
from pathlib import Path


def check_output_belongs_to(out: Path, source: Path, app: str) -> None:
    """Refuse to write ``app``'s results for the flight at ``source`` into ``out`` when ``out`` already holds the
    results of another flight (two flights whose folders share a name, e.g. ``p1/seq`` and ``p2/seq``, map to the
    same default folder). Results of the same flight are replaced, as before; an unreadable ``metrics.json`` is
    not judged.

    Raises:
        ValueError: ``out``'s ``metrics.json`` names another flight; the message names both and the way out.

    Example:
        >>> import tempfile
        >>> out = Path(tempfile.mkdtemp())
        >>> _ = (out / "metrics.json").write_text('{"sequence": "/data/p1/seq"}')
        >>> check_output_belongs_to(out, Path("/data/p1/seq"), "fly")  # the same flight: replaced
        >>> check_output_belongs_to(out, Path("/data/p2/seq"), "fly")
        Traceback (most recent call last):
        ...
        ValueError: ... holds fly results of another flight ('/data/p1/seq'), not of '/data/p2/seq': ...
    """
    try:
        earlier = json.loads((out / "metrics.json").read_text()).get("sequence")
    except (OSError, ValueError, AttributeError):
        return
    if earlier is not None and Path(earlier).resolve() != Path(source).resolve():
        raise ValueError(f"{str(out)!r} holds {app} results of another flight ({earlier!r}), not of "
                         f"{str(source)!r}: the two flights' folders share a name; pass out= to keep both")
