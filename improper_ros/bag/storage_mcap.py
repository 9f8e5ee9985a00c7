"""Read rosbag2 MCAP files record by record with the ``mcap`` library.

rosbags 0.11.9 yields no messages from some real ``ros2 bag record`` MCAP
files (rosbag2's own ``talker.mcap`` test bag), and it needs the summary
section that a killed recorder never writes. Streaming the records in file
order works for both: schemas and channels always precede their messages, so
a file cut anywhere gives every message before the cut.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from mcap.exceptions import EndOfFile
from mcap.records import Channel, Chunk, Footer, Message, Schema
from mcap.stream_reader import StreamReader

from improper_ros.bag.errors import BagError
from improper_ros.bag.layout import TopicInfo
from improper_ros.bag.mcap_chunks import ChunkRefused, chunk_records
from improper_ros.bag.raw import RawMessage


class McapFile:
    """One MCAP storage file; ``topics`` fills in as :meth:`messages` streams."""

    def __init__(self, file: Path) -> None:
        self.file = file
        self.topics: dict[str, TopicInfo] = {}

    def messages(self) -> Iterator[RawMessage]:
        """Yield every message in file order.

        Raises :class:`BagError` after the last readable message when the file
        is truncated or corrupt (``salvaged`` counts this file's messages).
        """
        schemas: dict[int, Schema] = {}
        channels: dict[int, tuple[str, str, tuple[str, str] | None]] = {}
        count = 0
        try:
            with self.file.open("rb") as stream:
                for outer in StreamReader(stream, emit_chunks=True).records:
                    if isinstance(outer, Footer):
                        return
                    for record in chunk_records(outer) if isinstance(outer, Chunk) else (outer,):
                        if isinstance(record, Message):
                            topic, msgtype, definition = channels[record.channel_id]
                            count += 1
                            yield RawMessage(topic, msgtype, record.log_time, record.data, definition)
                        elif isinstance(record, Schema):
                            schemas[record.id] = record
                        elif isinstance(record, Channel):
                            self._add_channel(record, schemas, channels)
        except ChunkRefused as error:
            raise BagError(self.file, f"corrupt MCAP ({error})", count) from None
        except FileNotFoundError:
            raise BagError(self.file, "storage file is missing", count) from None
        except EndOfFile:
            raise BagError(
                self.file,
                "file ends before the MCAP footer (truncated, or the recorder was killed)",
                count,
            ) from None
        except KeyError as error:
            raise BagError(
                self.file, f"corrupt: message on undeclared channel {error}", count
            ) from None
        except Exception as error:  # mcap raises struct/zstd/value errors on damaged bytes
            reason = f"{type(error).__name__}: {error}" if str(error) else type(error).__name__
            raise BagError(self.file, f"corrupt MCAP ({reason})", count) from None

    def _add_channel(
        self,
        record: Channel,
        schemas: dict[int, Schema],
        channels: dict[int, tuple[str, str, tuple[str, str] | None]],
    ) -> None:
        schema = schemas.get(record.schema_id)
        definition = None
        if schema is not None and schema.data:
            definition = (schema.encoding, schema.data.decode("utf-8", "replace"))
        msgtype = schema.name if schema is not None else ""
        channels[record.id] = (record.topic, msgtype, definition)
        self.topics.setdefault(
            record.topic,
            TopicInfo(record.topic, msgtype, record.metadata.get("offered_qos_profiles", "")),
        )
