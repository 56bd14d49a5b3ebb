"""alter-sim's simulator: an offroad MuJoCo world, an ATV, camera, VLP-32C LiDAR, odometry and truth.

Importing it registers the Gymnasium environments (``sim.envs``)."""

import sim.envs  # noqa: F401  (registers AlterSim/OffroadDrive-v0)
