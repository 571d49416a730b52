"""Pipeline stages in Python, over iceoryx2's own Python bindings.

``messages`` holds the record layouts (ctypes twins of ``shared::messages``), ``transport``
the typed ports, ``runtime`` what every stage does around its algorithm; ``opencv_detector``
is a stage built on them. docs/python-stages.md shows how to write one.
"""
