"""The onnxruntime implementation of :class:`densetnt_rt.backend.Backend` for one bundle."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from densetnt_rt.errors import ModelError
from densetnt_rt.model.manifest import Manifest

_ORT_TYPES = {"tensor(float)": "float32", "tensor(bool)": "bool", "tensor(int64)": "int64"}


def session_options(threads: int):
    import onnxruntime as ort

    so = ort.SessionOptions()
    so.intra_op_num_threads = threads
    so.inter_op_num_threads = 1
    so.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    so.log_severity_level = 3
    # Shapes change with every scene and the CPU arena would keep the largest calls' blocks: memory stays flat
    # without it, at some cost in time (docs/speed.md, "what was tried").
    so.enable_cpu_mem_arena = False
    so.enable_mem_pattern = False
    # Each of the three sessions has its own thread pool, and a spinning pool would take a core from the next one.
    so.add_session_config_entry("session.intra_op.allow_spinning", "0")
    return so


def execution_providers(provider: str) -> list[str]:
    """onnxruntime providers for a short name (``cpu``, ``cuda``, ``tensorrt``, ``openvino``, ``coreml``, ``dml``)
    or a full provider name, CPU last as the fallback for operators the provider lacks; a ModelError naming the
    available ones when this onnxruntime build does not have it."""
    import onnxruntime as ort

    short = {
        "cpu": "CPUExecutionProvider",
        "cuda": "CUDAExecutionProvider",
        "tensorrt": "TensorrtExecutionProvider",
        "openvino": "OpenVINOExecutionProvider",
        "coreml": "CoreMLExecutionProvider",
        "dml": "DmlExecutionProvider",
    }
    name = short.get(provider.lower(), provider)
    available = ort.get_available_providers()
    if name not in available:
        names = ", ".join(k for k, v in short.items() if v in available)
        raise ModelError(
            f"execution provider {provider!r} is not available in this onnxruntime build "
            f"(available: {names or ', '.join(available)})"
        )
    return [name] if name == "CPUExecutionProvider" else [name, "CPUExecutionProvider"]


class OrtBackend:
    """One onnxruntime session per graph of ``model.json`` (three, six with the shared goal context, eight with the
    map encoded apart), each signature checked against it."""

    def __init__(self, manifest: Manifest, threads: int = 2, provider: str = "cpu") -> None:
        import onnxruntime as ort

        self.manifest = manifest
        opts = session_options(threads)
        providers = execution_providers(provider)
        self.sessions = {}
        for name, spec in manifest.graphs.items():
            path = Path(manifest.folder) / spec.file
            try:
                sess = ort.InferenceSession(str(path), sess_options=opts, providers=providers)
            except Exception as e:  # noqa: BLE001 - onnxruntime raises its own exception types
                raise ModelError(f"{path}: onnxruntime cannot load the graph ({str(e).splitlines()[0]})") from None
            _check_signature(path, sess, spec)
            self.sessions[name] = sess
        self._names = {n: [i.name for i in s.get_inputs()] for n, s in self.sessions.items()}
        self.has_shared_context = "goal_context" in self.sessions
        self.has_map_stream = "agent_encoder" in self.sessions

    def _run(self, graph: str, *arrays: np.ndarray) -> list[np.ndarray]:
        """The graph on ``arrays`` in the contract's order; arrays past the graph's own inputs are not fed."""
        return self.sessions[graph].run(None, dict(zip(self._names[graph], arrays)))

    def encode(self, vectors, vector_mask, polyline_mask, poses=None):
        # a target-frame encoder has no poses input (it reads none); a scene encoder needs them
        arrays = (vectors, vector_mask, polyline_mask) + (() if poses is None else (poses,))
        if len(arrays) < len(self._names["encoder"]):
            raise ModelError(f"{self.manifest.folder}: this scene-encoder bundle needs the polyline poses")
        feats, ctx = self._run("encoder", *arrays)
        return feats, ctx

    def encode_map(self, vectors, vector_mask, polyline_mask, poses):
        map_features, feats = self._run("map_encoder", vectors, vector_mask, polyline_mask, poses)
        return map_features, feats

    def encode_agents(self, vectors, vector_mask, polyline_mask, poses, map_features, map_poses, map_mask):
        args = (vectors, vector_mask, polyline_mask, poses, np.ascontiguousarray(map_features), map_poses, map_mask)
        feats, ctx = self._run("agent_encoder", *args)
        return feats, ctx

    def score_goals(
        self,
        stage,
        goals,
        goal_mask,
        element_features,
        polyline_mask,
        target_context,
        prefixes,
        prefix_mask,
        element_routes=None,
    ):
        routes = () if element_routes is None else (np.ascontiguousarray(element_routes),)
        (lp,) = self._run(
            "goal_scorer",
            stage,
            goals,
            goal_mask,
            np.ascontiguousarray(element_features),
            polyline_mask,
            np.ascontiguousarray(target_context),
            prefixes,
            prefix_mask,
            *routes,
        )
        return lp

    def context_keys(self, stage, element_features):
        (keys,) = self._run("context_keys", stage, np.ascontiguousarray(element_features))
        return keys

    def goal_context(self, stage, goals, keys, polyline_mask):
        (context,) = self._run("goal_context", stage, goals, np.ascontiguousarray(keys), polyline_mask)
        return context

    def score_context(
        self,
        stage,
        goals,
        goal_mask,
        context,
        target_context,
        prefixes,
        prefix_mask,
        element_features=None,
        element_mask=None,
        element_routes=None,
    ):
        args = (stage, goals, goal_mask, np.ascontiguousarray(context), np.ascontiguousarray(target_context))
        elements = () if element_features is None else (np.ascontiguousarray(element_features), element_mask)
        routes = () if element_routes is None else (np.ascontiguousarray(element_routes),)
        (lp,) = self._run("context_scorer", *args, prefixes, prefix_mask, *elements, *routes)
        return lp

    @property
    def context_reads_elements(self) -> bool:
        """Whether the context scorer reads the target's elements (a ``goal_route`` model's)."""
        spec = self.manifest.graphs.get("context_scorer")
        return spec is not None and any(name == "element_features" for name, _ in spec.inputs)

    @property
    def reads_routes(self) -> bool:
        """Whether the scorers read the elements' lane route features (a ``goal_route: lane`` model's)."""
        return any(name == "element_routes" for name, _ in self.manifest.graphs["goal_scorer"].inputs)

    def complete(self, goal_sets, element_features, polyline_mask, target_context):
        (traj,) = self._run("completer", goal_sets, element_features, polyline_mask, target_context)
        return traj


def _check_signature(path: Path, sess, spec) -> None:
    got_in = tuple((i.name, _ORT_TYPES.get(i.type, i.type)) for i in sess.get_inputs())
    got_out = tuple((o.name, _ORT_TYPES.get(o.type, o.type)) for o in sess.get_outputs())
    if got_in != spec.inputs or got_out != spec.outputs:
        raise ModelError(
            f"{path}: graph signature {list(got_in)} -> {list(got_out)} differs from model.json "
            f"{list(spec.inputs)} -> {list(spec.outputs)}"
        )
