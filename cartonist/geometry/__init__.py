"""The kernel boundary: the only place that imports OCP (``occ``) or build123d (``b3d``)."""
