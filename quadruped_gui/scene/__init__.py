"""The display-free 3D scene (``scene3d``): view matrices, primitives, paint order, overlays."""
