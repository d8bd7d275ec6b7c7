"""Convert: rotations from one spec to another.

``arrays``: :class:`Converter`, the array-level engine (device, precision, sign, strictness).
``tables``: the table level (rotation groups of an Arrow table or DataFrame, passthrough
columns), and :func:`convert`, the public entry point for arrays and tables alike.
"""
