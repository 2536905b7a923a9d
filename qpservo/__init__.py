"""qpservo: QP-constrained stereo image-based visual servoing (Enyedy et al.), over Zenoh."""

__version__ = "0.1.0"
