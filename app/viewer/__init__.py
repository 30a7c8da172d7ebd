"""The viser viewer: the 3D scene, one panel per concern, the live charts."""
