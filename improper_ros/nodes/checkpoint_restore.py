"""The mixer's `checkpoint_path` at start-up: refuse what is not ours, set aside what is ours but bad.

- a folder, a fifo, a user's file (anything without the checkpoint format marker): the mixer did
  not write it, so it refuses to start (exit 2, one line) rather than move or overwrite it;
- a checkpoint of ours that fails any check (unreadable, not JSON, a field of the wrong type,
  length or range, NaN theta, another mixer's controllers or algorithm): moved aside to
  `<name>.invalid-<n>` (or `.mismatch-<n>`), one WARN naming the file and the reason, and a fresh
  start. The path is then free, so a restart cannot meet the same file again: no restart loop.
"""

from __future__ import annotations

from typing import Any

from improper_ros.core.checkpoint import CheckpointError, NotOurCheckpoint, load_checkpoint, set_aside
from improper_ros.core.checkpoint_schema import CheckpointInvalid, CheckpointMismatch, check_mixer_checkpoint
from improper_ros.nodes.checked_parameters import StartupParameterError

ALLOWED = "a file path for the mixer's checkpoint: absent, or a checkpoint a mixer wrote; empty = none"


def move_aside(path: str, reason: str, logger: Any, mismatch: bool = False) -> None:
    """Keep an unusable checkpoint of ours under another name; WARN naming it and why."""
    try:
        aside = f"kept as {set_aside(path, 'mismatch' if mismatch else 'invalid')}"
    except OSError as error:
        aside = f"could not be moved aside ({error.strerror}); the next save replaces it"
    logger.warn(f"checkpoint {path} {reason}; starting from scratch, the file is {aside}")


def restore_failed(path: str, error: ValueError, logger: Any) -> None:
    """The learner refused the checkpoint when the first state built it: aside, and say why."""
    if isinstance(error, CheckpointInvalid):
        move_aside(path, f"is invalid: {error}", logger)
    else:
        move_aside(path, f"does not fit this mixer: {error}", logger, mismatch=True)


def read_checkpoint_or_start_fresh(path: str, controllers: list[str] | None, algorithm: str,
                                   logger: Any) -> dict[str, Any] | None:
    """The checked payload to restore, or None (nothing there, or set aside).

    StartupParameterError for a path the mixer must not touch; controllers None (no learned
    controllers) checks the path only and leaves the file alone.
    """
    try:
        payload = load_checkpoint(path)
        if payload is None or controllers is None:
            return None
        check_mixer_checkpoint(payload, controllers, algorithm)
        logger.info(f"checkpoint {path} is valid; it is restored when the first state arrives")
        return payload
    except NotOurCheckpoint as error:
        raise StartupParameterError("mixer", "checkpoint_path", path, ALLOWED, str(error)) from None
    except CheckpointMismatch as error:
        move_aside(path, f"does not fit this mixer: {error}", logger, mismatch=True)
    except (CheckpointError, ValueError) as error:
        move_aside(path, f"is invalid: {error}", logger)
    return None
