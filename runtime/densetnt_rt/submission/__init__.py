"""Challenge submission files from ``densetnt.predictions/1`` JSON lines: the Waymo Open Motion
``MotionChallengeSubmission`` (binary protobuf, encoded here without protobuf) and the Argoverse 2 parquet."""

from densetnt_rt.submission.av2 import write_av2_parquet
from densetnt_rt.submission.read import ScenarioPredictions, read_predictions
from densetnt_rt.submission.waymo import WaymoMetadata, waymo_submission

__all__ = ["ScenarioPredictions", "WaymoMetadata", "read_predictions", "waymo_submission", "write_av2_parquet"]
