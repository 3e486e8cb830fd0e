"""Co-simulation master: FMUs and Python controllers in the loop, results, and the
linear-stability analyses."""
