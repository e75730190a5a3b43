"""``python -m data_gen.verify root=DIR``: check every chunk of a native data set (after copying it, say).

Each Blosc chunk file's length is checked against its header first (a truncated chunk would crash the decoder,
see :func:`posenet_lab.data.store.check_chunk`), then every chunk is decoded. Prints one line per bad chunk and exits
with status 1 if there is any; a data set that is whole prints ``ok`` with its counts.
"""

from __future__ import annotations

import sys
from pathlib import Path

from posenet_lab.cli import parse_options
from posenet_lab.data import store


def verify(root: str | Path) -> list[str]:
    """The problems found in the native data set at ``root`` (empty: every chunk is whole)."""
    group = store.open_native(root)
    num_pairs, chunk_size = int(group.attrs["num_pairs"]), int(group.attrs["chunk_size"])
    chunks = range(-(-num_pairs // chunk_size))
    problems = []
    for array in store.BLOSC_ARRAYS:
        for chunk in chunks:
            try:
                store.check_chunk(root, array, chunk)
                group[array][chunk * chunk_size : (chunk + 1) * chunk_size]  # decodes it
            except store.CorruptChunkError as error:
                problems.append(str(error))
            except Exception as error:  # noqa: BLE001 - the codecs raise several types for damaged data
                problems.append(f"chunk {chunk} of array {array!r} cannot be decoded ({type(error).__name__}: "
                                f"{error})")
    for array in ("texture", "done"):
        try:
            group[array][:]
        except Exception as error:  # noqa: BLE001
            problems.append(f"array {array!r} cannot be decoded ({type(error).__name__}: {error})")
    return problems


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    options, _ = parse_options(argv, "python -m data_gen.verify root=DIR", allowed={"root"}, required={"root"})
    try:
        problems = verify(options["root"])
    except store.DatasetError as error:
        raise SystemExit(f"error: {error}") from None
    for problem in problems:
        print(problem)
    if problems:
        print(f"data_gen.verify: {len(problems)} bad chunk(s) in {options['root']}", file=sys.stderr)
        return 1
    group = store.open_native(options["root"])
    print(f"data_gen.verify: ok, {group.attrs['num_pairs']} pairs in chunks of {group.attrs['chunk_size']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
