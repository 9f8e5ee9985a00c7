"""Transitions (s, m, r, s', probabilities used, done) as JSON-ready lists, for checkpoints."""

from __future__ import annotations

from typing import Any

import numpy as np


def encode_rows(rows: list[tuple]) -> list[list[Any]]:
    return [
        [list(map(float, s)), int(m), float(r), list(map(float, s2)),
         None if p is None else list(map(float, p)), bool(d)]
        for s, m, r, s2, p, d in rows
    ]


def decode_rows(rows: list[list[Any]]) -> list[tuple]:
    return [
        (np.asarray(s, dtype=float), int(m), float(r), np.asarray(s2, dtype=float),
         None if p is None else np.asarray(p, dtype=float), bool(d))
        for s, m, r, s2, p, d in rows
    ]
