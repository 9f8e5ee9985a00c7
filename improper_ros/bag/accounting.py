"""What a recorder knows it missed: per topic, messages recorded against the DDS writer's own count.

Every DDS writer numbers its samples 1, 2, 3, ... (rclpy's message info calls it
`publication_sequence_number`). A topic with one writer therefore tells the
recorder how many messages that writer had published up to the newest one
received: a first message numbered 865 means 864 were published before the
recorder matched, a jump from 10 to 13 means two were lost on the way. Nothing
in this needs the publisher's cooperation.

Rules (`TopicAccount.note`):

- `published` is the sum, over the topic's writers one after another, of the
  highest number seen from each; a number not above the previous one starts a
  new writer (a publisher restarted: its numbers start again at 1).
- `missing` = published - recorded. It is None, not checked, when the topic had
  more than one writer at once (their numbers interleave and rclpy does not say
  which writer sent a message) or when the middleware gave no numbers.
- Messages a writer publishes after the newest one received are not seen here;
  the publisher's own count (a simulator's final status) closes that end.

The recorder stores the accounts at close in metadata.yaml's custom_data under
ACCOUNTING_KEY (JSON); `read_accounting` reads them back, checked.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

from improper_ros.bag.errors import BagError
from improper_ros.bag.layout import resolve_bag

ACCOUNTING_KEY = "improper_ros.recorder.accounting"
# the /diagnostics statuses a recording is checked against (DiagnosticStatus.name; hardware_id: the node)
RECORDER_STATUS = "improper_ros: recorder"  # ready, and per topic "recorded|published|missing <topic>"
SIMULATOR_STATUS = "improper_ros: simulator"  # phase, "published <topic>", sim_seconds, wall_seconds
PUBLISHED = "published "  # key prefix: "published /odom" -> messages the node published on /odom


@dataclass
class TopicAccount:
    recorded: int = 0
    published: int = 0  # by the writers' sequence numbers
    writers: int = 0  # most publishers matched at once
    numbered: bool = True  # every message came with a sequence number
    last_sequence: int = 0

    def note(self, sequence: int | None) -> None:
        """One message recorded, with its writer's sequence number (None if the middleware gives none)."""
        self.recorded += 1
        if sequence is None:
            self.numbered = False
        elif sequence > self.last_sequence:
            self.published += sequence - self.last_sequence
            self.last_sequence = sequence
        else:  # the next writer: its numbers start again
            self.published += sequence
            self.last_sequence = sequence

    @property
    def missing(self) -> int | None:
        """Messages the writer published that are not recorded (None: not known, see the module docstring)."""
        if not self.numbered or self.writers > 1:
            return None
        return self.published - self.recorded

    def as_dict(self) -> dict[str, int | bool | None]:
        fields = asdict(self)
        del fields["last_sequence"]
        return {**fields, "missing": self.missing}


def accounting_json(accounts: dict[str, TopicAccount]) -> str:
    return json.dumps({topic: account.as_dict() for topic, account in sorted(accounts.items())},
                      sort_keys=True, allow_nan=False)


def read_accounting(bag: Path | str) -> dict[str, dict[str, int | bool | None]] | None:
    """The recorder's accounts of `bag` per topic; None when the bag has none (another recorder, or a
    recorder that was killed before it wrote metadata.yaml); BagError when they are malformed."""
    layout = resolve_bag(bag)
    text = layout.custom_data.get(ACCOUNTING_KEY)
    if text is None:
        return None
    where = layout.path / "metadata.yaml"
    try:
        document = json.loads(text, parse_constant=_refuse_constant)
    except ValueError as error:
        raise BagError(where, f"custom_data {ACCOUNTING_KEY} is not JSON ({error})") from None
    if not isinstance(document, dict):
        raise BagError(where, f"custom_data {ACCOUNTING_KEY} is not a mapping of topics")
    accounts = {}
    for topic, entry in document.items():
        counts = ("recorded", "published", "writers")
        if not isinstance(entry, dict) or not all(_is_count(entry.get(k)) for k in counts):
            raise BagError(where, f"custom_data {ACCOUNTING_KEY}: {topic!r} lacks whole counts recorded, published "
                                  "and writers")
        account = TopicAccount(entry["recorded"], entry["published"], entry["writers"], bool(entry.get("numbered")))
        accounts[topic] = account.as_dict()
    return accounts


def _is_count(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _refuse_constant(name: str) -> None:
    raise ValueError(f"{name} is not JSON")
