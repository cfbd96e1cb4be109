"""densetnt_export: ONNX export of the encoder, goal scorer and completer graphs into a checked bundle.

``bundle.export_bundle(model, BundleConfig(...), out_dir)`` is the entry point (``densetnt export`` calls it):
``signature`` (the graph contract), ``wrappers`` (one module per graph), ``onnx_export`` (dynamo, TorchScript
fallback), ``parity`` (onnxruntime vs torch), ``manifest`` (model.json).
"""
