"""The MCAP run record under the name its callers first imported it by: the layout is in
``schema``, writing in ``writer``, reading in ``reader``, a killed file in ``recovery``."""

from .capture import run_metadata
from .jsonable import flat_metadata, to_json
from .reader import RunRecord, read_record, resume_from_record
from .recovery import Recovery
from .schema import (
    CHECKPOINT_MEDIA_TYPE,
    ENCODINGS,
    METADATA_END,
    METADATA_RUN,
    METADATA_SCENE,
    METADATA_SUMMARY,
    SCENE_ATTACHMENT,
    TOPIC_EVENTS,
    TOPIC_MEASUREMENTS,
    TOPIC_PARTICLES,
    TOPIC_STATS,
    TOPIC_WALL_SEGMENTS,
    TOPIC_WALLS,
    checkpoint_name,
)
from .writer import RecordWriter

__all__ = [
    "CHECKPOINT_MEDIA_TYPE",
    "ENCODINGS",
    "METADATA_END",
    "METADATA_RUN",
    "METADATA_SCENE",
    "METADATA_SUMMARY",
    "SCENE_ATTACHMENT",
    "TOPIC_EVENTS",
    "TOPIC_MEASUREMENTS",
    "TOPIC_PARTICLES",
    "TOPIC_STATS",
    "TOPIC_WALL_SEGMENTS",
    "TOPIC_WALLS",
    "RecordWriter",
    "Recovery",
    "RunRecord",
    "checkpoint_name",
    "flat_metadata",
    "read_record",
    "resume_from_record",
    "run_metadata",
    "to_json",
]
