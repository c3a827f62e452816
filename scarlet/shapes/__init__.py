"""Shapes: the Shape and its facts, built-in shapes, reading, repair and fusion.

Also the placed meshes of an aggregate and their STL writer.
"""
