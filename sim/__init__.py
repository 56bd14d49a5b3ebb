"""alter-sim's simulator: an offroad MuJoCo world, an ATV, camera, VLP-32C LiDAR, odometry and truth."""
