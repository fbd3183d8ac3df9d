"""rotkit.Slerp and rotkit.RotationSpline (scipy's interface) (SKELETON)."""


class Slerp:
    def __init__(self, times, rotations):
        raise NotImplementedError("Slerp: not implemented yet")


class RotationSpline:
    def __init__(self, times, rotations):
        raise NotImplementedError("RotationSpline: not implemented yet")
