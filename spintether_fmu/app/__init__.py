"""The application layer: the ``spintether`` command line, the demo and the reproduction
report. It imports every other layer and is imported by none of them."""
