"""The MuJoCo plant: the simulated robot, its disturbances, and when it counts as fallen."""
