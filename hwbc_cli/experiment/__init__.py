"""Experiments: scenario files (schema and reader), trajectories, references, the run loop."""
