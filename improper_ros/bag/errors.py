"""The one exception the bag layer raises, so callers never see a storage library's traceback.

A damaged bag is still worth reading: the error says which file is damaged, why,
and how many messages were salvaged before the damage, so a user can decide
whether the salvaged part is enough.
"""

from __future__ import annotations

from pathlib import Path


class BagError(Exception):
    """A bag could not be opened, or could only be read in part.

    ``path`` is the file (or folder) at fault and ``salvaged`` the number of
    messages that were read successfully before the error was raised.
    """

    def __init__(self, path: Path | str, problem: str, salvaged: int = 0) -> None:
        self.path = Path(path)
        self.problem = problem
        self.salvaged = salvaged
        super().__init__(f"{self.path}: {problem} (salvaged {salvaged} messages)")
