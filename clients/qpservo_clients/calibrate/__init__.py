"""`qpservo calibrate`: each camera's pose from the robot's own fingertip markers."""
