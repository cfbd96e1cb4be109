"""The Waymo Open Motion Dataset ``Scenario`` proto, defined in code (no TensorFlow, no generated ``_pb2``).

The messages are built as a ``FileDescriptorProto`` with the field numbers of Waymo's ``scenario.proto`` and
``map.proto`` (proto2, package ``waymo.open_dataset``), added to a private descriptor pool and turned into
message classes by ``message_factory``. Fields this reader does not declare are kept by protobuf as unknown
fields and ignored, so newer files (e.g. with ``compressed_frame_laser_data``) still decode.

The same schema is also built a second time in package ``densetnt.waymo_raw`` with the bulky repeated
fields (:data:`RAW_FIELDS`: polylines, polygons and track states) declared ``repeated bytes``: parsing that
variant leaves each point or state as its serialized bytes, which :mod:`densetnt_rt.readers.waymo.wire` decodes
in bulk with numpy instead of building one Python message object per point.
"""

from __future__ import annotations

from typing import Final, NoReturn

from google.protobuf import descriptor_pb2, descriptor_pool, message, message_factory

from densetnt_rt.errors import InputError

PACKAGE: Final = "waymo.open_dataset"
RAW_PACKAGE: Final = "densetnt.waymo_raw"

_F = descriptor_pb2.FieldDescriptorProto
_SCALARS: Final = {
    "double": _F.TYPE_DOUBLE,
    "float": _F.TYPE_FLOAT,
    "int32": _F.TYPE_INT32,
    "int64": _F.TYPE_INT64,
    "bool": _F.TYPE_BOOL,
    "string": _F.TYPE_STRING,
}

# Enum name -> ((value name, number), ...), in the order of Waymo's proto files.
ENUMS: Final[dict[str, tuple[tuple[str, int], ...]]] = {
    "Track.ObjectType": (
        ("TYPE_UNSET", 0),
        ("TYPE_VEHICLE", 1),
        ("TYPE_PEDESTRIAN", 2),
        ("TYPE_CYCLIST", 3),
        ("TYPE_OTHER", 4),
    ),
    "RequiredPrediction.DifficultyLevel": (("NONE", 0), ("LEVEL_1", 1), ("LEVEL_2", 2)),
    "LaneCenter.LaneType": (
        ("TYPE_UNDEFINED", 0),
        ("TYPE_FREEWAY", 1),
        ("TYPE_SURFACE_STREET", 2),
        ("TYPE_BIKE_LANE", 3),
    ),
    "RoadLine.RoadLineType": (
        ("TYPE_UNKNOWN", 0),
        ("TYPE_BROKEN_SINGLE_WHITE", 1),
        ("TYPE_SOLID_SINGLE_WHITE", 2),
        ("TYPE_SOLID_DOUBLE_WHITE", 3),
        ("TYPE_BROKEN_SINGLE_YELLOW", 4),
        ("TYPE_BROKEN_DOUBLE_YELLOW", 5),
        ("TYPE_SOLID_SINGLE_YELLOW", 6),
        ("TYPE_SOLID_DOUBLE_YELLOW", 7),
        ("TYPE_PASSING_DOUBLE_YELLOW", 8),
    ),
    "RoadEdge.RoadEdgeType": (
        ("TYPE_UNKNOWN", 0),
        ("TYPE_ROAD_EDGE_BOUNDARY", 1),
        ("TYPE_ROAD_EDGE_MEDIAN", 2),
    ),
    "TrafficSignalLaneState.State": (
        ("LANE_STATE_UNKNOWN", 0),
        ("LANE_STATE_ARROW_STOP", 1),
        ("LANE_STATE_ARROW_CAUTION", 2),
        ("LANE_STATE_ARROW_GO", 3),
        ("LANE_STATE_STOP", 4),
        ("LANE_STATE_CAUTION", 5),
        ("LANE_STATE_GO", 6),
        ("LANE_STATE_FLASHING_STOP", 7),
        ("LANE_STATE_FLASHING_CAUTION", 8),
    ),
}

# Message name -> ((field name, number, type, repeated), ...). A type is a scalar name, "Msg" or "enum:Name".
# A field tuple with a fifth element names the oneof it belongs to.
MESSAGES: Final[dict[str, tuple[tuple, ...]]] = {
    "MapPoint": (("x", 1, "double", False), ("y", 2, "double", False), ("z", 3, "double", False)),
    "BoundarySegment": (
        ("lane_start_index", 1, "int32", False),
        ("lane_end_index", 2, "int32", False),
        ("boundary_feature_id", 3, "int64", False),
        ("boundary_type", 4, "enum:RoadLine.RoadLineType", False),
    ),
    "LaneNeighbor": (
        ("feature_id", 1, "int64", False),
        ("self_start_index", 2, "int32", False),
        ("self_end_index", 3, "int32", False),
        ("neighbor_start_index", 4, "int32", False),
        ("neighbor_end_index", 5, "int32", False),
        ("boundaries", 6, "BoundarySegment", True),
    ),
    "LaneCenter": (
        ("speed_limit_mph", 1, "double", False),
        ("type", 2, "enum:LaneCenter.LaneType", False),
        ("interpolating", 3, "bool", False),
        ("polyline", 8, "MapPoint", True),
        ("entry_lanes", 9, "int64", True),
        ("exit_lanes", 10, "int64", True),
        ("left_neighbors", 11, "LaneNeighbor", True),
        ("right_neighbors", 12, "LaneNeighbor", True),
        ("left_boundaries", 13, "BoundarySegment", True),
        ("right_boundaries", 14, "BoundarySegment", True),
    ),
    "RoadLine": (("type", 1, "enum:RoadLine.RoadLineType", False), ("polyline", 2, "MapPoint", True)),
    "RoadEdge": (("type", 1, "enum:RoadEdge.RoadEdgeType", False), ("polyline", 2, "MapPoint", True)),
    "StopSign": (("lane", 1, "int64", True), ("position", 2, "MapPoint", False)),
    "Crosswalk": (("polygon", 1, "MapPoint", True),),
    "SpeedBump": (("polygon", 1, "MapPoint", True),),
    "Driveway": (("polygon", 1, "MapPoint", True),),
    "MapFeature": (
        ("id", 1, "int64", False),
        ("lane", 3, "LaneCenter", False, "feature_data"),
        ("road_line", 4, "RoadLine", False, "feature_data"),
        ("road_edge", 5, "RoadEdge", False, "feature_data"),
        ("stop_sign", 7, "StopSign", False, "feature_data"),
        ("crosswalk", 8, "Crosswalk", False, "feature_data"),
        ("speed_bump", 9, "SpeedBump", False, "feature_data"),
        ("driveway", 10, "Driveway", False, "feature_data"),
    ),
    "TrafficSignalLaneState": (
        ("lane", 1, "int64", False),
        ("state", 2, "enum:TrafficSignalLaneState.State", False),
        ("stop_point", 3, "MapPoint", False),
    ),
    "DynamicMapState": (("lane_states", 1, "TrafficSignalLaneState", True),),
    "ObjectState": (
        ("center_x", 2, "double", False),
        ("center_y", 3, "double", False),
        ("center_z", 4, "double", False),
        ("length", 5, "float", False),
        ("width", 6, "float", False),
        ("height", 7, "float", False),
        ("heading", 8, "float", False),
        ("velocity_x", 9, "float", False),
        ("velocity_y", 10, "float", False),
        ("valid", 11, "bool", False),
    ),
    "Track": (
        ("id", 1, "int32", False),
        ("object_type", 2, "enum:Track.ObjectType", False),
        ("states", 3, "ObjectState", True),
    ),
    "RequiredPrediction": (
        ("track_index", 1, "int32", False),
        ("difficulty", 2, "enum:RequiredPrediction.DifficultyLevel", False),
    ),
    "Scenario": (
        ("timestamps_seconds", 1, "double", True),
        ("tracks", 2, "Track", True),
        ("objects_of_interest", 4, "int32", True),
        ("scenario_id", 5, "string", False),
        ("sdc_track_index", 6, "int32", False),
        ("dynamic_map_states", 7, "DynamicMapState", True),
        ("map_features", 8, "MapFeature", True),
        ("current_time_index", 10, "int32", False),
        ("tracks_to_predict", 11, "RequiredPrediction", True),
    ),
}


# (message, field) pairs that the raw variant declares as ``repeated bytes``.
RAW_FIELDS: Final = frozenset(
    {
        ("LaneCenter", "polyline"),
        ("RoadLine", "polyline"),
        ("RoadEdge", "polyline"),
        ("Crosswalk", "polygon"),
        ("SpeedBump", "polygon"),
        ("Driveway", "polygon"),
        ("Track", "states"),
    }
)


def _add_field(msg: descriptor_pb2.DescriptorProto, spec: tuple, oneofs: list[str], package: str, raw: bool) -> None:
    name, number, kind, repeated = spec[:4]
    f = msg.field.add(name=name, number=number)
    f.label = _F.LABEL_REPEATED if repeated else _F.LABEL_OPTIONAL
    if raw and (msg.name, name) in RAW_FIELDS:
        f.type = _F.TYPE_BYTES
    elif kind in _SCALARS:
        f.type = _SCALARS[kind]
    elif kind.startswith("enum:"):
        f.type = _F.TYPE_ENUM
        f.type_name = f".{package}.{kind[5:]}"
    else:
        f.type = _F.TYPE_MESSAGE
        f.type_name = f".{package}.{kind}"
    if len(spec) > 4:
        if spec[4] not in oneofs:
            oneofs.append(spec[4])
            msg.oneof_decl.add(name=spec[4])
        f.oneof_index = oneofs.index(spec[4])


def _file_descriptor(package: str, raw: bool) -> descriptor_pb2.FileDescriptorProto:
    fd = descriptor_pb2.FileDescriptorProto(name=f"{package.replace('.', '/')}.proto", package=package, syntax="proto2")
    messages: dict[str, descriptor_pb2.DescriptorProto] = {}
    for name, fields in MESSAGES.items():
        msg = fd.message_type.add(name=name)
        messages[name] = msg
        oneofs: list[str] = []
        for spec in fields:
            _add_field(msg, spec, oneofs, package, raw)
    for qualified, values in ENUMS.items():
        owner, enum_name = qualified.split(".")
        enum = messages[owner].enum_type.add(name=enum_name)
        for value_name, number in values:
            enum.value.add(name=value_name, number=number)
    return fd


def _classes(pool: descriptor_pool.DescriptorPool, package: str, raw: bool) -> dict[str, type[message.Message]]:
    pool.Add(_file_descriptor(package, raw))
    return {name: message_factory.GetMessageClass(pool.FindMessageTypeByName(f"{package}.{name}")) for name in MESSAGES}


_POOL: Final = descriptor_pool.DescriptorPool()
CLASSES: Final = _classes(_POOL, PACKAGE, raw=False)
RAW_CLASSES: Final = _classes(_POOL, RAW_PACKAGE, raw=True)
Scenario: Final = CLASSES["Scenario"]
ScenarioRaw: Final = RAW_CLASSES["Scenario"]


def enum_names(qualified: str) -> dict[int, str]:
    """Number -> value name of one enum, e.g. ``enum_names("Track.ObjectType")[1] == "TYPE_VEHICLE"``."""
    return {number: name for name, number in ENUMS[qualified]}


class Where:
    """Raises InputError for record ``record`` of file ``name``, e.g. ``a.tfrecord: record 2: tracks[5]: ...``."""

    def __init__(self, name: str, record: int) -> None:
        self.name, self.record = name, record

    def fail(self, where: str, reason: str) -> NoReturn:
        raise InputError(self.name, f"record {self.record}: {where}" if where else f"record {self.record}", reason)


def parse_scenario(data: bytes, path: str, record: int, *, raw: bool = True) -> message.Message:
    """Decode one record's bytes as a ``ScenarioRaw`` (or a ``Scenario``); malformed bytes raise InputError.

    The raw variant does not look inside :data:`RAW_FIELDS`; :mod:`~densetnt_rt.readers.waymo.wire` checks those.
    """
    scenario = ScenarioRaw() if raw else Scenario()
    try:
        scenario.ParseFromString(data)
    except message.DecodeError as e:
        raise InputError(path, f"record {record}", f"not a Waymo Scenario proto ({e})") from None
    return scenario
