"""What training hands to the web app: ONNX graphs and latent atlases (onnx), public/
manifest and skeleton (publish), golden fixtures for the TypeScript tests (fixtures,
model_fixtures with its seeded generator fixture_random) and weights-only checkpoints
of shipped models (promote)."""
