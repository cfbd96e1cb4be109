"""The Waymo reader's hand-written descriptor against the published schema: field numbers and labels of
waymo-research/waymo-open-dataset src/waymo_open_dataset/protos/scenario.proto and map.proto (Apache-2.0),
transcribed here from that text, not from the reader. A renumbered or relabelled field decodes silently wrong; this catches it."""

from __future__ import annotations

from densetnt_rt.readers.waymo.proto import MESSAGES

# message -> {field: (number, repeated)} as published in scenario.proto and map.proto (proto2)
PUBLISHED = {
    "ObjectState": {
        "center_x": (2, False),
        "center_y": (3, False),
        "center_z": (4, False),
        "length": (5, False),
        "width": (6, False),
        "height": (7, False),
        "heading": (8, False),
        "velocity_x": (9, False),
        "velocity_y": (10, False),
        "valid": (11, False),
    },
    "Track": {"id": (1, False), "object_type": (2, False), "states": (3, True)},
    "DynamicMapState": {"lane_states": (1, True)},
    "RequiredPrediction": {"track_index": (1, False), "difficulty": (2, False)},
    "TrafficSignalLaneState": {"lane": (1, False), "state": (2, False), "stop_point": (3, False)},
    "MapFeature": {
        "id": (1, False),
        "lane": (3, False),
        "road_line": (4, False),
        "road_edge": (5, False),
        "stop_sign": (7, False),
        "crosswalk": (8, False),
        "speed_bump": (9, False),
        "driveway": (10, False),
    },
    "MapPoint": {"x": (1, False), "y": (2, False), "z": (3, False)},
    "BoundarySegment": {
        "lane_start_index": (1, False),
        "lane_end_index": (2, False),
        "boundary_feature_id": (3, False),
        "boundary_type": (4, False),
    },
    "LaneNeighbor": {
        "feature_id": (1, False),
        "self_start_index": (2, False),
        "self_end_index": (3, False),
        "neighbor_start_index": (4, False),
        "neighbor_end_index": (5, False),
        "boundaries": (6, True),
    },
    "LaneCenter": {
        "speed_limit_mph": (1, False),
        "type": (2, False),
        "interpolating": (3, False),
        "polyline": (8, True),
        "entry_lanes": (9, True),
        "exit_lanes": (10, True),
        "left_neighbors": (11, True),
        "right_neighbors": (12, True),
        "left_boundaries": (13, True),
        "right_boundaries": (14, True),
    },
    "RoadEdge": {"type": (1, False), "polyline": (2, True)},
    "RoadLine": {"type": (1, False), "polyline": (2, True)},
    "StopSign": {"lane": (1, True), "position": (2, False)},
    "Crosswalk": {"polygon": (1, True)},
    "SpeedBump": {"polygon": (1, True)},
    "Driveway": {"polygon": (1, True)},
    "Scenario": {
        "timestamps_seconds": (1, True),
        "tracks": (2, True),
        "objects_of_interest": (4, True),
        "scenario_id": (5, False),
        "sdc_track_index": (6, False),
        "dynamic_map_states": (7, True),
        "map_features": (8, True),
        "current_time_index": (10, False),
        "tracks_to_predict": (11, True),
    },
}


def test_every_declared_message_uses_the_published_field_numbers():
    assert set(MESSAGES) <= set(PUBLISHED), set(MESSAGES) - set(PUBLISHED)
    for message, fields in PUBLISHED.items():
        if message not in MESSAGES:
            continue
        declared = {
            spec[0]: (spec[1], spec[3]) for spec in MESSAGES[message]
        }  # (name, number, type, repeated[, oneof])
        for name, want in fields.items():
            if name in declared:  # the reader may leave out fields it does not read (center_z, height, ...)
                assert declared[name] == want, f"{message}.{name}: reader {declared[name]}, published {want}"
        assert set(declared) <= set(fields), f"{message}: fields not in the published schema"


def test_the_fields_the_converter_reads_are_all_declared():
    state = {spec[0] for spec in MESSAGES["ObjectState"]}
    assert {"center_x", "center_y", "heading", "velocity_x", "velocity_y", "valid", "length", "width"} <= state
    scenario = {spec[0] for spec in MESSAGES["Scenario"]}
    assert {
        "timestamps_seconds",
        "tracks",
        "current_time_index",
        "tracks_to_predict",
        "sdc_track_index",
        "map_features",
        "dynamic_map_states",
        "scenario_id",
    } <= scenario


def test_map_feature_kinds_share_the_published_oneof():
    kinds = [spec for spec in MESSAGES["MapFeature"] if len(spec) == 5]
    assert {spec[0] for spec in kinds} == set(PUBLISHED["MapFeature"]) - {"id"}
    assert {spec[4] for spec in kinds} == {"feature_data"}
