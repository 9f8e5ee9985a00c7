"""The cost of rejecting an MCAP whose chunk is compressed zeros: the mcap library's walk vs bag.mcap_chunks.

    .venv/bin/python bench/bag_zero_chunk.py [--zeros 1000000] [--repeats 3] [--json build/bag_zero_chunk.json]

"before" reads the file as bag.storage_mcap did until the chunk cap (mcap's StreamReader with
emit_chunks=False: the chunk decompressed whole, then every zero-length record of opcode 0
skipped); "after" is bag.reader.bag_info today. Both run here side by side, best of `repeats`.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))

from bag_cases import zero_chunk_mcap  # noqa: E402
from mcap.stream_reader import StreamReader  # noqa: E402

from improper_ros.bag.errors import BagError  # noqa: E402
from improper_ros.bag.reader import bag_info  # noqa: E402


def _before(path: Path) -> None:
    with path.open("rb") as stream:
        try:
            for _ in StreamReader(stream, emit_chunks=False).records:
                pass
        except Exception:  # the old reader turned this into a BagError: the file has no footer
            return


def _after(path: Path) -> None:
    try:
        bag_info(path)
    except BagError:
        return
    raise AssertionError("the zero chunk was accepted")


def _best(action, path: Path, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        action(path)
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--zeros", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "zeros.mcap"
        zero_chunk_mcap(path, args.zeros)
        result = {"file_bytes": path.stat().st_size, "zeros": args.zeros,
                  "before_s": _best(_before, path, args.repeats), "after_s": _best(_after, path, args.repeats)}
    result["ratio"] = result["before_s"] / result["after_s"]
    result["command"] = " ".join(["bench/bag_zero_chunk.py", *sys.argv[1:]])
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1))
    print(f"{result['file_bytes']}-byte MCAP, a chunk of {args.zeros} zeros: before {result['before_s']:.3f} s, "
          f"after {result['after_s']:.4f} s ({result['ratio']:.0f}x faster to reject)")


if __name__ == "__main__":
    main()
