"""Waymo Open Motion Prediction challenge submissions: a ``MotionChallengeSubmission`` (motion_submission.proto)
with, per scenario, ``single_predictions``: per object up to 6 ``ScoredTrajectory`` of 16 points, the 10 Hz
prediction at future steps 5, 10, ..., 80 (scenario steps 15, 20, ..., 90 when the current step is 10), with
``confidence`` the mode's probability.

Field numbers (motion_submission.proto): MotionChallengeSubmission scenario_predictions 1, submission_type 2,
account_name 3, unique_method_name 4, authors 5, affiliation 6, description 7, method_link 8, uses_lidar_data 9,
uses_camera_data 10, uses_public_model_pretraining 11, num_model_parameters 12; ChallengeScenarioPredictions
scenario_id 1, single_predictions 2; PredictionSet predictions 1; SingleObjectPrediction object_id 1,
trajectories 2; ScoredTrajectory trajectory 1, confidence 2; Trajectory center_x 2, center_y 3 (packed).
"""

from __future__ import annotations

from dataclasses import dataclass

from densetnt_rt.errors import InputError
from densetnt_rt.submission import protowire as pw
from densetnt_rt.submission.read import CHALLENGE_MAX_MODES as MAX_MODES
from densetnt_rt.submission.read import ScenarioPredictions

MOTION_PREDICTION = 1
STRIDE = 5  # 10 Hz -> the challenge's 2 Hz
POINTS = 16  # 8 s at 2 Hz
STEPS_NEEDED = STRIDE * POINTS  # 80 future steps


@dataclass(frozen=True)
class WaymoMetadata:
    """The submission's header fields (the challenge requires the three uses_* flags and the parameter count)."""

    account_name: str = ""
    method_name: str = "densetnt"
    authors: tuple[str, ...] = ()
    affiliation: str = ""
    description: str = ""
    method_link: str = ""
    num_model_parameters: str = ""
    uses_lidar_data: bool = False
    uses_camera_data: bool = False
    uses_public_model_pretraining: bool = False


def waymo_submission(scenarios: list[ScenarioPredictions], meta: WaymoMetadata, name: str) -> bytes:
    """The serialized MotionChallengeSubmission; InputError (naming ``name``) for a prediction the format cannot
    hold: more than 6 modes, fewer than 80 future steps, a track id that is not an integer."""
    out = bytearray()
    for s in scenarios:
        out += pw.bytes_field(1, _scenario(s, name))
    out += pw.int_field(2, MOTION_PREDICTION)
    header = (
        (3, meta.account_name),
        (4, meta.method_name),
        (6, meta.affiliation),
        (7, meta.description),
        (8, meta.method_link),
        (12, meta.num_model_parameters),
    )
    for number, text in header:
        if text:
            out += pw.string_field(number, text)
    for author in meta.authors:
        out += pw.string_field(5, author)
    out += pw.int_field(9, meta.uses_lidar_data) + pw.int_field(10, meta.uses_camera_data)
    out += pw.int_field(11, meta.uses_public_model_pretraining)
    return bytes(out)


def _scenario(s: ScenarioPredictions, name: str) -> bytes:
    objects = b"".join(pw.bytes_field(1, _object(s, i, name)) for i in range(len(s.track_ids)))
    return pw.string_field(1, s.scenario_id) + pw.bytes_field(2, objects)


def _object(s: ScenarioPredictions, i: int, name: str) -> bytes:
    where = f"scenario {s.scenario_id} track {s.track_ids[i]}"
    try:
        object_id = int(s.track_ids[i])
    except ValueError:
        raise InputError(name, where, "a Waymo object id must be an integer (the scenario's track id)") from None
    prob, traj = s.probabilities[i], s.trajectories[i]
    if len(prob) > MAX_MODES:
        raise InputError(name, where, f"{len(prob)} modes; the challenge takes at most {MAX_MODES} (predict with --k)")
    if traj.shape[1] < STEPS_NEEDED:
        raise InputError(name, where, f"{traj.shape[1]} future steps; the challenge needs {STEPS_NEEDED} at 10 Hz")
    points = traj[:, STRIDE - 1 : STEPS_NEEDED : STRIDE]  # (K, 16, 2): future steps 5, 10, ..., 80
    scored = b""
    for k in range(len(prob)):
        trajectory = pw.packed_floats(2, points[k, :, 0]) + pw.packed_floats(3, points[k, :, 1])
        scored += pw.bytes_field(2, pw.bytes_field(1, trajectory) + pw.float_field(2, float(prob[k])))
    return pw.int_field(1, object_id) + scored


def parameter_count_text(count: int) -> str:
    """12345 -> "12K", 3_400_000 -> "3M" (the challenge's integer-with-suffix form)."""
    for suffix, scale in (("T", 10**12), ("B", 10**9), ("M", 10**6), ("K", 10**3)):
        if count >= scale:
            return f"{round(count / scale)}{suffix}"
    return str(count)
