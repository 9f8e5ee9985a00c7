"""The recorder's accounting (bag/accounting.py): per topic, messages recorded against the DDS writer's own
sequence numbers; stored in metadata.yaml's custom_data and read back checked."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from improper_ros.bag.accounting import ACCOUNTING_KEY, TopicAccount, accounting_json, read_accounting
from improper_ros.bag.errors import BagError
from improper_ros.bag.writer import BagWriter


def _noted(sequences: list[int | None], writers: int = 1) -> TopicAccount:
    account = TopicAccount(writers=writers)
    for sequence in sequences:
        account.note(sequence)
    return account


def test_loss_at_the_start_and_on_the_way_is_counted() -> None:
    assert _noted([1, 2, 3]).as_dict() == {"recorded": 3, "published": 3, "writers": 1, "numbered": True,
                                           "missing": 0}
    assert _noted([865, 866]).missing == 864  # matched after the writer had sent 864
    assert _noted([1, 2, 5, 6]).missing == 2  # two lost on the way


def test_a_restarted_writer_adds_its_own_count() -> None:
    account = _noted([1, 2, 3, 1, 2])  # killed after 3, restarted: its numbers start again
    assert (account.published, account.missing) == (5, 0)


def test_several_writers_or_no_numbers_are_not_checked() -> None:
    assert _noted([1, 1, 2, 2], writers=2).missing is None
    assert _noted([1, None, 3]).missing is None


def test_accounting_round_trips_through_metadata(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic("counter", "std_msgs/msg/Int32")
        bag.set_custom_data(ACCOUNTING_KEY, accounting_json({"/counter": _noted([3, 4])}))
    assert read_accounting(tmp_path / "bag") == {"/counter": {"recorded": 2, "published": 4, "writers": 1,
                                                              "numbered": True, "missing": 2}}


def test_a_bag_without_accounting_has_none(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic("counter", "std_msgs/msg/Int32")
    assert read_accounting(tmp_path / "bag") is None


@pytest.mark.parametrize(("custom_data", "problem"), [
    ("not a mapping", "custom_data is 'not a mapping', not a mapping of strings to strings"),
    ({ACCOUNTING_KEY: "{not json"}, "is not JSON"),
    ({ACCOUNTING_KEY: '{"/x": {"recorded": NaN, "published": 1, "writers": 1}}'}, "is not JSON"),
    ({ACCOUNTING_KEY: '["/x"]'}, "is not a mapping of topics"),
    ({ACCOUNTING_KEY: '{"/x": {"recorded": -1, "published": 1, "writers": 1}}'}, "lacks whole counts"),
    ({ACCOUNTING_KEY: '{"/x": {"recorded": true, "published": 1, "writers": 1}}'}, "lacks whole counts"),
])
def test_malformed_accounting_is_one_bag_error(tmp_path: Path, custom_data: object, problem: str) -> None:
    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic("counter", "std_msgs/msg/Int32")
    metadata = tmp_path / "bag" / "metadata.yaml"
    document = yaml.safe_load(metadata.read_text())
    document["rosbag2_bagfile_information"]["custom_data"] = custom_data
    metadata.write_text(yaml.safe_dump(document))
    with pytest.raises(BagError, match=problem.replace("(", r"\(").replace(")", r"\)")):
        read_accounting(tmp_path / "bag")
