"""Model bundles: ``model.json`` manifests, onnxruntime sessions, packs of one bundle per agent type."""
