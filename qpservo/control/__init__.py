"""The controller core: stereo features, tasks, limits, control laws, `Controller.step`.

Pure and transport-free (an import-linter contract): a function of the measured
fingertip pixels, the joint state, the calibrated cameras and the target to a joint
command and a status.
"""
