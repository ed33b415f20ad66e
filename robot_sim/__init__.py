"""A MuJoCo bimanual robot: model, control, grasping and head-camera perception."""
