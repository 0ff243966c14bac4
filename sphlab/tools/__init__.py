"""Tools for the method's users: benchmarks of speed against error, stress tests."""
