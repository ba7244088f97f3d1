"""The panda world: a Franka Panda arm with IK, a head RGB-D camera and the episodes it runs."""
