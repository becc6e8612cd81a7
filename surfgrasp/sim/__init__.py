"""PyBullet simulation: scene, scanning camera, free-floating Panda hand, lift test.

The package imports none of its modules: import them by name (`surfgrasp.sim.config` stays
free of pybullet, so the config schema and every stage can use it; lift workers do not pay
for the camera's open3d).
"""
