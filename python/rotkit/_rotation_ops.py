"""Rotation.mean / reduce / create_group / align_vectors and rotkit's extras (SKELETON)."""


def mean(rotation, weights=None, axis=None, **kwargs):
    raise NotImplementedError("Rotation.mean: not implemented yet")


def reduce(rotation, left=None, right=None, return_indices=False):
    raise NotImplementedError("Rotation.reduce: not implemented yet")


def create_group(cls, group, axis="Z"):
    raise NotImplementedError("Rotation.create_group: not implemented yet")


def align_vectors(cls, a, b, weights=None, return_sensitivity=False):
    raise NotImplementedError("Rotation.align_vectors: not implemented yet")
