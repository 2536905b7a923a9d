"""`qpservo camera`: stereo images from real devices or video files, on the sim's keys."""
