"""densetnt_export: ONNX export of the encoder, goal scorer and completer graphs."""
