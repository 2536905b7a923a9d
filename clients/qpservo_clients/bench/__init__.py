"""Benchmarks of the controller, the sim, perception and the service (`qpservo bench`)."""
