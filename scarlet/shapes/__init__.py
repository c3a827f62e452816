"""Shapes: the Shape and its facts, built-in shapes, mesh-file reading, repair, multi-body
fusion, and placed meshes with their STL writer."""
