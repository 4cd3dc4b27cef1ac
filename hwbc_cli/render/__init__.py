"""Replays of finished runs: videos (MuJoCo offscreen), the interactive viewer, contact figures."""
